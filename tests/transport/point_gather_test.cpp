// transport::PointGather (hierarchical.h): the gather of a solution's
// reflected radiosity at any point through the hierarchy, as `probe` and
// `grid` use it, against closure. Inside a closed cube every direction of a
// point's hemisphere ends on a surface, so with R = 1 everywhere the gather
// is the sum of the visible form factors, 1, whatever the mesh, the links
// and the near field: an oracle the code does not produce. Points on the
// faces and points in the air (a work plane: no face, face -1) both.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <vector>

#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "support/scenes.h"
#include "transport/hierarchical.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

struct Probe {
  Vec3 x, n;
  int face;
};

// Points on every face of the unit cube (inward normals) and in the air
// inside it, with random directions.
std::vector<Probe> probes(const scene::Scene& s, bool air_avoids_block) {
  std::vector<Probe> out;
  Rng rng(7);
  for (int f = 0; f < 6; ++f) {
    const scene::Face& face = s.faces[std::size_t(f)];
    for (int k = 0; k < 8; ++k) {
      const double u = 0.05 + 0.9 * rng.uniform(), v = 0.05 + 0.9 * rng.uniform();
      // Bilinear in the face's four corners.
      const Vec3 x = face.vertices[0] * ((1 - u) * (1 - v)) + face.vertices[1] * (u * (1 - v)) +
                     face.vertices[2] * (u * v) + face.vertices[3] * ((1 - u) * v);
      out.push_back({x, face.normal, f});
    }
  }
  while (out.size() < 48 + 40) {
    const Vec3 x{0.1 + 0.8 * rng.uniform(), 0.1 + 0.8 * rng.uniform(), 0.05 + 0.9 * rng.uniform()};
    // The floating block of furnace_cube(true) is [0.3, 0.6] x [0.3, 0.7] x [0.1, 0.4].
    if (air_avoids_block && x.x > 0.25 && x.x < 0.65 && x.y > 0.25 && x.y < 0.75 && x.z < 0.45) continue;
    const double z = 2 * rng.uniform() - 1, a = 2 * kPi * rng.uniform(), r = std::sqrt(1 - z * z);
    out.push_back({x, Vec3{r * std::cos(a), r * std::sin(a), z}, -1});
  }
  return out;
}

TEST(PointGather, ClosureInAnEmptyCubeForConstantAndLinearElements) {
  const scene::Scene s = test::furnace_cube(false);
  const mesh::Mesh m = mesh::uniform_mesh(s, 0.2);
  const basis::Dofs dofs = basis::linear_dofs(m);
  const raytrace::RayScene rays(s);
  const TransportOptions o;
  for (const bool linear : {false, true}) {
    const std::vector<Rgb> one(linear ? std::size_t(dofs.count()) : m.elements.size(), Rgb::all(1));
    const PointGather gather(s, m, linear ? &dofs : nullptr, rays, o, one);
    double worst = 0;
    const std::vector<Probe> points = probes(s, false);
    for (std::size_t k = 0; k < points.size(); ++k) {
      const Probe& p = points[k];
      worst = std::max(worst, std::abs(gather.gather(p.x, p.n, p.face, k)[1] - 1));
    }
    // Nothing occludes: every link's visible fraction is 1 and its factor
    // exact (Lambert's contour sum), every near element's too, so only the
    // float storage of the weights (6e-8 each, some hundred of them) and
    // the planar links' first-order term (zero for constant R) remain. The
    // bound is ten times what float rounding can reach. Caught by it: a
    // walk that skips the clusters for a point on no face (the gather of a
    // work plane once returned 0 there), and elements that cross a point's
    // tangent plane taken for hidden when none of their shadow rays fell
    // in front of it (a worst 0.35% here, for points in the air, before
    // point_in_front, kernel_internal.h).
    EXPECT_LT(worst, 1e-5) << (linear ? "linear" : "constant") << " elements";
  }
}

TEST(PointGather, ClosureInACubeWithAFloatingBlock) {
  const scene::Scene s = test::furnace_cube(true);
  const mesh::Mesh m = mesh::uniform_mesh(s, 0.15);
  const raytrace::RayScene rays(s);
  const TransportOptions o;
  const std::vector<Rgb> one(m.elements.size(), Rgb::all(1));
  const PointGather gather(s, m, nullptr, rays, o, one);
  double sum = 0, worst = 0;
  const std::vector<Probe> points = probes(s, true);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const Probe& p = points[k];
    const double g = gather.gather(p.x, p.n, p.face, k)[1];
    sum += g - 1;
    worst = std::max(worst, std::abs(g - 1));
  }
  const double mean = sum / double(points.size());
  std::printf("[ gather ] cube with a block, %zu points: mean G - 1 %.2e, worst %.2e\n", points.size(), mean,
              worst);
  // With the block the visible fractions are estimated by shadow rays,
  // each element's and each link's apart, so the sum is 1 only in
  // expectation. Measured: mean 8e-6, worst 0.0047 (a point next to the
  // block, whose near elements carry a few rays each). The bounds: the
  // worst twice the measured; the mean at 1e-3, over the mean's own noise
  // (the worst over the square root of 88 points, 5e-4).
  EXPECT_LT(std::abs(mean), 1e-3);
  EXPECT_LT(worst, 0.01);
}

}  // namespace
}  // namespace penumbra::transport
