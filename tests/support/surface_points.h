// Random points on a scene's surfaces, for the tests and the benchmarks
// that need receivers spread over a scene the way its faces are.
#pragma once

#include <cstddef>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"
#include "util/rng.h"

namespace penumbra::test {

// A point on a face, with the face's normal.
struct SurfacePoint {
  Vec3 x, n;
  int face = -1;
};

// `count` points uniform on random triangles of random faces of s (faces
// drawn uniformly, then one of their triangles, then a point on it), each
// with its face's normal.
inline std::vector<SurfacePoint> random_surface_points(const scene::Scene& s, std::size_t count, Rng& rng) {
  std::vector<SurfacePoint> pts;
  while (pts.size() < count) {
    const int f = int(rng.uniform() * double(s.faces.size()));
    const scene::Face& face = s.faces[std::size_t(f)];
    if (face.triangles.empty()) continue;
    const auto& t = face.triangles[std::size_t(rng.uniform() * double(face.triangles.size()))];
    double a = rng.uniform(), c = rng.uniform();
    if (a + c > 1) a = 1 - a, c = 1 - c;
    const Vec3& p0 = face.vertices[std::size_t(t[0])];
    pts.push_back({p0 + (face.vertices[std::size_t(t[1])] - p0) * a + (face.vertices[std::size_t(t[2])] - p0) * c,
                   face.normal, f});
  }
  return pts;
}

}  // namespace penumbra::test
