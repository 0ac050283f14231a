#include "geometry/polygon2_cgal.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>

#include "geometry/polygon.h"

namespace penumbra {
namespace {
using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Vb = CGAL::Triangulation_vertex_base_with_info_2<int, K>;
using Fb = CGAL::Constrained_triangulation_face_base_2<K>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// No intersections are expected: the polygon is simple.
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::No_constraint_intersection_tag>;
}  // namespace

bool polygon_is_simple(const std::vector<Vec2>& poly) {
  if (poly.size() < 3) return false;
  CGAL::Polygon_2<K> p;
  for (const Vec2& v : poly) p.push_back(K::Point_2(v.x, v.y));
  return p.is_simple();
}

std::vector<std::array<int, 3>> triangulate_polygon(const std::vector<Vec2>& poly) {
  std::vector<std::array<int, 3>> tris;
  const int k = int(poly.size());
  if (k < 3) return tris;
  if (k == 3) {
    if (signed_area(poly) > 0) return {{0, 1, 2}};
    return {{0, 2, 1}};
  }
  Cdt cdt;
  std::vector<Cdt::Vertex_handle> vh(k);
  for (int i = 0; i < k; ++i) {
    vh[i] = cdt.insert(K::Point_2(poly[i].x, poly[i].y));
    vh[i]->info() = i;
  }
  for (int i = 0; i < k; ++i) cdt.insert_constraint(vh[i], vh[(i + 1) % k]);
  for (auto f = cdt.finite_faces_begin(); f != cdt.finite_faces_end(); ++f) {
    Vec2 c{0, 0};
    std::array<int, 3> t;
    for (int j = 0; j < 3; ++j) {
      t[j] = f->vertex(j)->info();
      c = c + poly[t[j]] * (1.0 / 3.0);
    }
    if (point_in_polygon(poly, c)) tris.push_back(t);
  }
  return tris;
}

}  // namespace penumbra
