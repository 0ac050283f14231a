// mesh.h: proximity_size.
#include <algorithm>
#include <memory>

#include "discontinuity/face_bvh.h"
#include "discontinuity/significance.h"
#include "mesh/mesh.h"
#include "util/error.h"

namespace penumbra::mesh {

SizeField proximity_size(const scene::Scene& scene, double largest, double ratio, double smallest) {
  if (!(ratio > 0) || !(smallest > 0) || !(smallest <= largest))
    throw std::logic_error("proximity_size: needs ratio > 0 and 0 < smallest <= largest");
  auto bvh = std::make_shared<const discontinuity::FaceBvh>(scene);
  const double eps = 1e-9 * scene.diameter();
  return [&scene, bvh, largest, ratio, smallest, eps](int face, const Vec3& x) {
    const Vec3& n = scene.faces[std::size_t(face)].normal;
    // Only faces nearer than largest / ratio can lower the size below largest.
    double best = largest / ratio;
    bvh->for_each_within(
        [&](const Bounds3& box, double) { return distance_squared(box, x) < best * best; },
        [&](int g) {
          if (g == face) return;
          const scene::Face& other = scene.faces[std::size_t(g)];
          bool in_front = false;
          for (const Vec3& v : other.vertices) in_front = in_front || dot(v - x, n) > eps;
          if (!in_front) return;
          best = std::min(best, length(discontinuity::closest_point_on_face(other, x) - x));
        });
    return std::clamp(ratio * best, smallest, largest);
  };
}

}  // namespace penumbra::mesh
