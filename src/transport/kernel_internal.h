// Pieces shared by the constant-element transport (transport.cpp) and the
// linear-element transport (linear_transport.cpp): the point-to-point kernel
// weight used by every visibility estimate, the per-row seeds, and the direct
// term at a set of collocation points. Internal to the transport module.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport::detail {

// The point-to-point kernel up to the constant 1/pi: cos(theta_x) cos(theta_y)
// / r^2 between x (unit normal n) and y (unit normal tn), each cosine clamped
// at 0 behind its surface. Zero when y = x.
inline double kernel_weight(const Vec3& x, const Vec3& n, const Vec3& y, const Vec3& tn) {
  Vec3 d = y - x;
  double r2 = length_squared(d);
  if (r2 == 0) return 0.0;
  return std::max(0.0, dot(n, d)) * std::max(0.0, -dot(tn, d)) / (r2 * r2);
}

// Seeds of matrix row i and of the direct term at collocation point i: a
// function of the row only, so that results do not depend on the thread count.
inline std::uint64_t matrix_row_seed(std::uint64_t seed, int i) {
  return Rng::mix(seed * 0x9E3779B97F4A7C15ULL + std::uint64_t(i));
}
inline std::uint64_t direct_row_seed(std::uint64_t seed, int i) {
  return Rng::mix(seed * 0x100000001b3ULL + std::uint64_t(i));
}

// Collocation points: position and the face each lies on (its normal is the
// face's).
struct CollocationPoints {
  std::vector<Vec3> point;
  std::vector<int> face;
};

// Fills t.direct (one entry per point), t.direct_rays and t.seconds_direct:
// DirectLight at every point, rows in parallel, with a progress line.
void compute_direct_term(const scene::Scene& scene, const raytrace::RayScene& rays,
                         const TransportOptions& options, const CollocationPoints& points,
                         Transport& t);

}  // namespace penumbra::transport::detail
