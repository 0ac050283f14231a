#include <gtest/gtest.h>
#include <cstdio>
#include <cstring>
#include "mesh/mesh.h"
#include "util/rng.h"
namespace penumbra::mesh {
std::uint64_t hash_mesh(const Mesh& m) {
  std::uint64_t h = 1469598103934665603ULL;
  auto mix = [&](const void* p, std::size_t n) { const unsigned char* c = (const unsigned char*)p; for (std::size_t i = 0; i < n; ++i) { h ^= c[i]; h *= 1099511628211ULL; } };
  for (auto& v : m.vertices) { mix(&v.position, sizeof(Vec3)); mix(&v.local, sizeof(Vec2)); mix(&v.face, sizeof(int)); }
  for (auto& e : m.elements) { mix(e.v.data(), 12); mix(e.edge_degree.data(), 3); }
  return h;
}
TEST(Baseline, UniformHashes) {
  Rng rng(5);
  scene::Scene s;
  s.materials.push_back({"grey", Rgb::all(0.5), Rgb::all(0)});
  const std::vector<std::vector<Vec3>> cube = {{{0, 0, 0}, {0, 1, 0}, {1, 1, 0}, {1, 0, 0}}, {{0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}}, {{0, 0, 0}, {1, 0, 0}, {1, 0, 1}, {0, 0, 1}}, {{0, 1, 0}, {0, 1, 1}, {1, 1, 1}, {1, 1, 0}}, {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0}}, {{1, 0, 0}, {1, 1, 0}, {1, 1, 1}, {1, 0, 1}}};
  for (auto& p : cube) { scene::Face f; f.vertices = p; f.material = 0; f.object = 0; scene::finish_face(f); s.faces.push_back(f); }
  for (int t = 0; t < 300; ++t) {
    const int n = 3 + int(rng.uniform() * 12);
    std::vector<Vec3> poly;
    for (int k = 0; k < n; ++k) { const double a = 2 * kPi * (k + 0.8 * rng.uniform()) / n, r = 0.1 + rng.uniform(); poly.push_back(Vec3(r * std::cos(a) + 5 * t, r * std::sin(a), 0.1 * rng.uniform() * 0)); }
    scene::Face f; f.vertices = poly; f.material = 0; f.object = 1 + t; scene::finish_face(f); s.faces.push_back(f);
  }
  for (double h : {0.3, 0.07, 0.02}) {
    const Mesh m = uniform_mesh(s, h);
    std::printf("BASELINE h %g: %zu elements hash %016llx\n", h, m.elements.size(), (unsigned long long)hash_mesh(m));
  }
}
}
