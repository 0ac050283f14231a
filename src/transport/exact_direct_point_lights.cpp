// The point lights of the exact direct light (exact_direct_internal.h): each
// one's I cos(theta) / r^2 where the open segment to it crosses no face,
// with exact orientation predicates on the faces' triangles.
#include <cmath>

#include "transport/exact_direct_internal.h"

namespace penumbra::transport {
using namespace backprojection;

void ExactDirect::add_point_lights(const Vec3& x, const Vec3& n, int receiver, Rgb& h) const {
  const FilteredPoint3 xp = filtered(x);
  for (const scene::PointLight& light : scene.point_lights) {
    Vec3 d = light.position - x;
    double r2 = length_squared(d);
    double cos_theta = dot(n, d) / std::sqrt(r2);
    if (!(r2 > 0) || !(cos_theta > 0)) continue;
    // Visibility: the open segment (x, light) must cross no face. Exact
    // orientation predicates on the faces' triangles. A segment that only
    // touches a face's plane at an end point (x on a wall, a light mounted
    // flush on the ceiling) or lies in the plane (grazing) is not blocked: only
    // a crossing with x and the light strictly on opposite sides of a triangle's
    // plane, through the closed triangle, blocks.
    const FilteredPoint3 lp = filtered(light.position);
    Bounds3 seg;
    seg.extend(x);
    seg.extend(light.position);
    // Whether some face blocks does not depend on the order the faces are
    // tried in: the hierarchy (boxes that meet the segment's box) gives the
    // same answer as the loop over all faces.
    auto blocks = [&](int f) {
      if (f == receiver) return false;
      const scene::Face& face = scene.faces[f];
      if (!impl->faces[f].bounds.overlaps(seg)) return false;
      for (const auto& t : face.triangles) {
        FilteredPoint3 a = filtered(face.vertices[t[0]]), b = filtered(face.vertices[t[1]]),
                       c = filtered(face.vertices[t[2]]);
        CGAL::Orientation ox = CGAL::orientation(a, b, c, xp);
        CGAL::Orientation ol = CGAL::orientation(a, b, c, lp);
        if (ox == CGAL::COPLANAR || ol == CGAL::COPLANAR || ox == ol) continue;
        // The line through x and the light passes through the closed triangle
        // iff the three edge orientations agree (or vanish).
        CGAL::Orientation o1 = CGAL::orientation(xp, lp, a, b);
        CGAL::Orientation o2 = CGAL::orientation(xp, lp, b, c);
        CGAL::Orientation o3 = CGAL::orientation(xp, lp, c, a);
        bool has_pos = o1 == CGAL::POSITIVE || o2 == CGAL::POSITIVE || o3 == CGAL::POSITIVE;
        bool has_neg = o1 == CGAL::NEGATIVE || o2 == CGAL::NEGATIVE || o3 == CGAL::NEGATIVE;
        if (!(has_pos && has_neg)) return true;
      }
      return false;
    };
    bool blocked = false;
    if (options.bvh_cull) {
      blocked = impl->tree->search(
          x, [&](const Bounds3& box) { return box.overlaps(seg); }, blocks, nullptr);
    } else {
      for (int f = 0; f < int(scene.faces.size()) && !blocked; ++f) blocked = blocks(f);
    }
    if (!blocked) h += light.intensity * (cos_theta / r2);
  }
}

}  // namespace penumbra::transport
