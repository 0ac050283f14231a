// The exact boolean of the back-projection (ExactDirect::factor, step 2 of
// exact_direct.cpp): the emitter, clipped to the point's front, minus the
// union of the projected occluders, with CGAL's exact polygon sets, and
// Lambert's contour sum over what is left.
#include <CGAL/Boolean_set_operations_2.h>

#include <algorithm>
#include <iterator>
#include <vector>

#include "geometry/lambert.h"
#include "transport/exact_direct_internal.h"

namespace penumbra::transport::backprojection {

double boolean_factor(const Vec3& x, const Vec3& n, const Frame& ef, const EmitterData& ed,
                      const std::vector<Vec2>& emitter_local, bool any_behind,
                      const std::vector<Shadow>& shadows, const std::vector<Vec2>& shadow_points,
                      std::vector<WholeShadow>& wholes) {
  std::vector<ExactPoint2> e_pts;
  e_pts.reserve(emitter_local.size());
  for (const Vec2& q : emitter_local) {
    ExactPoint2 p(q.x, q.y);
    if (e_pts.empty() || e_pts.back() != p) e_pts.push_back(p);
  }
  while (e_pts.size() > 1 && e_pts.front() == e_pts.back()) e_pts.pop_back();
  if (e_pts.size() < 3) return 0;
  ExactPolygon2 e_poly(e_pts.begin(), e_pts.end());
  if (e_poly.orientation() == CGAL::CLOCKWISE) e_poly.reverse_orientation();
  ExactPolygonSet2 visible(e_poly);

  if (any_behind) {
    ExactPolygon2 front = front_polygon(x, n, ef, ed);
    if (front.is_empty()) return 0;
    visible.intersection(front);
  }

  std::vector<ExactPolygon2> shadow_polygons;
  shadow_polygons.reserve(shadows.size());
  std::vector<ExactPoint2> hull;
  std::sort(wholes.begin(), wholes.end(),
            [](const WholeShadow& a, const WholeShadow& b) { return a.face < b.face; });
  auto polygon_of = [&](std::uint32_t first, std::uint32_t count) {
    hull.clear();
    for (std::uint32_t i = first; i < first + count; ++i)
      hull.emplace_back(shadow_points[i].x, shadow_points[i].y);
    shadow_polygons.emplace_back(hull.begin(), hull.end());
  };
  // In face order; a face with a whole polygon gives it once, for its pieces.
  std::size_t w = 0;
  for (std::size_t i = 0; i < shadows.size(); ++i) {
    const Shadow& sh = shadows[i];
    while (w < wholes.size() && wholes[w].face < sh.face) ++w;
    if (w < wholes.size() && wholes[w].face == sh.face) {
      if (i == 0 || shadows[i - 1].face != sh.face) polygon_of(wholes[w].first, wholes[w].count);
      continue;
    }
    polygon_of(sh.first, sh.count);
  }
  ExactPolygonSet2 shadow;
  shadow.join(shadow_polygons.begin(), shadow_polygons.end());
  visible.difference(shadow);

  std::vector<ExactPolygonWithHoles2> parts;
  visible.polygons_with_holes(std::back_inserter(parts));
  std::vector<Vec3> contour;
  const double scale = std::max(ed.hi_x - ed.lo_x, ed.hi_y - ed.lo_y);
  auto contour_sum = [&](const ExactPolygon2& p) {
    contour.clear();
    for (auto v = p.vertices_begin(); v != p.vertices_end(); ++v)
      contour.push_back(
          ef.to_world({to_double_tight(v->x(), scale), to_double_tight(v->y(), scale)}));
    return lambert_contour_sum(x, n, contour);
  };
  double factor = 0;
  for (const ExactPolygonWithHoles2& part : parts) {
    // CGAL gives outer boundaries counter-clockwise and holes clockwise: the
    // contour sum of a clockwise hole is minus the hole's factor.
    factor += contour_sum(part.outer_boundary());
    for (auto h = part.holes_begin(); h != part.holes_end(); ++h) factor += contour_sum(*h);
  }
  return std::max(0.0, factor);
}

}  // namespace penumbra::transport::backprojection
