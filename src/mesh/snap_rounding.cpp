// Snap rounding of a face's curves (discontinuity_mesher.cpp, "Snapping"):
// FaceMesher::build reads the exact arrangement of the pieces into doubles,
// and FaceMesher::snap_once finds and fixes one pass's violations of (I1)
// and (I2).

#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <bit>
#include <chrono>
#include <climits>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <queue>
#include <string>
#include <tuple>
#include <unordered_map>
#include <unordered_set>
#include <utility>

#include "geometry/polygon.h"
#include "mesh/boundary_points.h"
#include "mesh/cdt.h"
#include "mesh/mesh.h"
#include "mesh/face_mesher_internal.h"
#include "util/check.h"
#include "util/error.h"
#include "util/rng.h"
#include "util/union_find.h"

namespace penumbra::mesh::detail {

namespace {

// A uniform grid of vertex indices over the vertices' bounding box (CSR).
class VertexGrid {
 public:
  VertexGrid(const std::vector<SnapVertex>& vertices, const std::vector<int>& items, double tol) {
    lo = Vec2(INFINITY, INFINITY);
    Vec2 hi(-INFINITY, -INFINITY);
    for (int i : items) {
      lo = Vec2(std::min(lo.x, vertices[i].p.x), std::min(lo.y, vertices[i].p.y));
      hi = Vec2(std::max(hi.x, vertices[i].p.x), std::max(hi.y, vertices[i].p.y));
    }
    const double extent = std::max({hi.x - lo.x, hi.y - lo.y, tol});
    // About one vertex per cell, cells at least 4 tol wide (so a tol
    // neighbourhood spans at most 2 x 2 of them), at most 2^11 a side.
    h = std::max(4 * tol, extent / std::sqrt(double(items.size()) + 1));
    nx = std::min(2048, int((hi.x - lo.x) / h) + 1);
    ny = std::min(2048, int((hi.y - lo.y) / h) + 1);
    h = std::max(h, std::max((hi.x - lo.x) / nx, (hi.y - lo.y) / ny) * (1 + 1e-12));
    start.assign(std::size_t(nx) * ny + 1, 0);
    for (int i : items) ++start[cell(vertices[i].p) + 1];
    std::partial_sum(start.begin(), start.end(), start.begin());
    cells.resize(items.size());
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int i : items) cells[fill[cell(vertices[i].p)]++] = i;
  }

  int cx(double x) const { return std::clamp(int(std::floor((x - lo.x) / h)), 0, nx - 1); }
  int cy(double y) const { return std::clamp(int(std::floor((y - lo.y) / h)), 0, ny - 1); }

  // Calls visit(i) for the vertices in the cells of column ix, rows iy0..iy1.
  template <typename Visit>
  void visit_column(int ix, int iy0, int iy1, Visit&& visit) const {
    for (int iy = iy0; iy <= iy1; ++iy) {
      const std::size_t c = std::size_t(iy) * nx + ix;
      for (int k = start[c]; k < start[c + 1]; ++k) visit(cells[k]);
    }
  }

  // Calls visit(i) for the vertices in the cells that the segment a-b, grown
  // by r, overlaps (column by column, so a long edge costs its length in
  // cells, not its bounding box's area).
  template <typename Visit>
  void visit_segment(const Vec2& a, const Vec2& b, double r, Visit&& visit) const {
    const double x_min = std::min(a.x, b.x), x_max = std::max(a.x, b.x);
    const int ix0 = cx(x_min - r), ix1 = cx(x_max + r);
    for (int ix = ix0; ix <= ix1; ++ix) {
      // The segment's y over the column's x range, widened by r.
      const auto [y0, y1] = segment_y_range(a, b, lo.x + ix * h - r, lo.x + (ix + 1) * h + r);
      visit_column(ix, cy(y0 - r), cy(y1 + r), visit);
    }
  }

 private:
  Vec2 lo;
  double h = 1;
  int nx = 1, ny = 1;
  std::vector<int> start, cells;
  std::size_t cell(const Vec2& p) const { return std::size_t(cy(p.y)) * nx + cx(p.x); }
};

}  // namespace

Snapshot FaceMesher::build() {
  pieces.clear();
  first_piece.assign(curves.size() + 1, 0);
  std::vector<Traits::Curve_2> input;
  for (std::size_t c = 0; c < curves.size(); ++c) {
    first_piece[c] = int(pieces.size());
    const std::vector<Vec2>& pts = curves[c].points;
    for (std::size_t j = 0; j + 1 < pts.size(); ++j) {
      pieces.push_back({int(c), pts[j], pts[j + 1]});
      input.emplace_back(SegmentTraits::Curve_2(Epeck::Point_2(pts[j].x, pts[j].y),
                                                Epeck::Point_2(pts[j + 1].x, pts[j + 1].y)),
                         int(pieces.size()) - 1);
    }
  }
  first_piece[curves.size()] = int(pieces.size());
  Arrangement arr;
  CGAL::insert(arr, input.begin(), input.end());
  PENUMBRA_DCHECK(arr.is_valid());  // CGAL's own consistency check, debug builds only

  Snapshot s;
  std::unordered_set<Vec2, PointHash> fixed;
  std::unordered_map<Vec2, int, PointHash> end_points;  // -> first curve
  for (std::size_t c = 0; c < curves.size(); ++c)
    for (const Vec2& p : curves[c].points) {
      if (curves[c].edge >= 0)
        fixed.insert(p);
      else
        end_points.emplace(p, int(c));  // curves in order: the first one stays
    }
  for (auto v = arr.vertices_begin(); v != arr.vertices_end(); ++v) {
    v->set_data(int(s.vertices.size()));
    SnapVertex sv;
    sv.p = Vec2(round_coordinate(v->point().x()), round_coordinate(v->point().y()));
    s.vertices.push_back(sv);
  }
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    e->set_data(int(s.edges.size()));
    e->twin()->set_data(int(s.edges.size()));
    SnapEdge se;
    se.a = e->source()->data();
    se.b = e->target()->data();
    for (int piece : e->curve().data()) {
      se.pieces.push_back(piece);
      const Curve& c = curves[pieces[piece].curve];
      if (c.edge >= 0) {
        ++se.boundary_pieces;
        for (int v : {se.a, se.b})
          s.vertices[v].boundary_edge = std::min(s.vertices[v].boundary_edge, c.edge);
      } else {
        se.degree = std::min(se.degree, c.degree);
      }
    }
    std::sort(se.pieces.begin(), se.pieces.end());
    s.edges.push_back(std::move(se));
  }

  // Inside: an odd number of boundary curves crossed on the way from the
  // unbounded face (as mesh_polygon marks its domain).
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) f->set_data(-1);
  std::queue<Arrangement::Face_handle> queue;
  arr.unbounded_face()->set_data(0);
  queue.push(arr.unbounded_face());
  auto visit_ccb = [&](Arrangement::Face_handle f, Arrangement::Ccb_halfedge_circulator first) {
    Arrangement::Ccb_halfedge_circulator h = first;
    do {
      const Arrangement::Face_handle g = h->twin()->face();
      if (g->data() < 0) {
        g->set_data(f->data() ^ (s.edges[h->data()].boundary_pieces & 1));
        queue.push(g);
      }
    } while (++h != first);
  };
  while (!queue.empty()) {
    const Arrangement::Face_handle f = queue.front();
    queue.pop();
    for (auto c = f->outer_ccbs_begin(); c != f->outer_ccbs_end(); ++c) visit_ccb(f, *c);
    for (auto c = f->inner_ccbs_begin(); c != f->inner_ccbs_end(); ++c) visit_ccb(f, *c);
  }
  for (auto f = arr.faces_begin(); f != arr.faces_end(); ++f) {
    PENUMBRA_CHECK_GE(f->data(), 0);  // every face reached
    s.regions += f->data() == 1;
  }
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    SnapEdge& se = s.edges[e->data()];
    se.inside = e->face()->data() == 1 || e->twin()->face()->data() == 1;
    if (se.inside) s.vertices[se.a].inside = s.vertices[se.b].inside = true;
  }
  for (SnapVertex& v : s.vertices) {
    v.relevant = v.inside || distance_to_boundary(face.local, v.p) < tol;
    if (fixed.count(v.p)) {
      v.cls = kFixed;
    } else if (v.boundary_edge != INT_MAX) {
      v.cls = kOnBoundary;
    } else if (auto it = end_points.find(v.p); it != end_points.end()) {
      v.cls = kEndPoint;
      v.owner = it->second;
    } else {
      v.cls = kCrossing;
    }
  }
  for (SnapEdge& e : s.edges)
    e.relevant = e.inside || (s.vertices[e.a].relevant && s.vertices[e.b].relevant);
  return s;
}

FaceMesher::SnapResult FaceMesher::snap_once(const Snapshot& s, DiscontinuityMeshStats& stats) {
  const int nv = int(s.vertices.size());
  std::vector<int> relevant;
  for (int i = 0; i < nv; ++i)
    if (s.vertices[i].relevant) relevant.push_back(i);
  if (relevant.empty()) return SnapResult::kClean;
  const VertexGrid grid(s.vertices, relevant, tol);
  auto distance = [&](int i, int j) { return length(s.vertices[i].p - s.vertices[j].p); };

  // (I1): clusters of vertices closer than tol. Two distinct input boundary
  // points are never joined directly (the face's own geometry is not ours
  // to change).
  UnionFind clusters(nv);
  bool any_pair = false;
  for (int i : relevant) {
    const Vec2 p = s.vertices[i].p;
    for (int ix = grid.cx(p.x - tol); ix <= grid.cx(p.x + tol); ++ix)
      grid.visit_column(ix, grid.cy(p.y - tol), grid.cy(p.y + tol), [&](int j) {
        if (j <= i || distance(i, j) >= tol) return;
        if (s.vertices[i].cls == kFixed && s.vertices[j].cls == kFixed &&
            s.vertices[i].p != s.vertices[j].p)
          return;
        clusters.unite(std::size_t(i), std::size_t(j));
        any_pair = true;
      });
  }
  std::vector<Vec2> pos(nv);
  std::vector<char> pinned(nv, 0), in_cluster(nv, 0);
  for (int i = 0; i < nv; ++i) pos[i] = s.vertices[i].p;
  std::size_t moved = 0;
  if (any_pair) {
    std::unordered_map<int, std::vector<int>> members;
    for (int i : relevant) members[int(clusters.find(std::size_t(i)))].push_back(i);
    for (int root : relevant) {
      auto it = members.find(root);
      if (it == members.end() || it->second.size() < 2) continue;
      const std::vector<int>& m = it->second;
      std::vector<int> fixed;
      for (int i : m)
        if (s.vertices[i].cls == kFixed) fixed.push_back(i);
      for (int i : m) {
        in_cluster[i] = pinned[i] = 1;
        int to = i;
        if (!fixed.empty()) {
          // To the nearest input boundary point (ties: the first).
          if (s.vertices[i].cls != kFixed)
            for (int f : fixed)
              if (to == i || distance(i, f) < distance(i, to)) to = f;
        } else {
          // By class, then the end point of the earliest segment (so that
          // of two coinciding segments the first one stays as it was), then
          // position.
          for (int j : m) {
            const SnapVertex &a = s.vertices[j], &b = s.vertices[to];
            if (std::tie(a.cls, a.owner, a.p.x, a.p.y) < std::tie(b.cls, b.owner, b.p.x, b.p.y))
              to = j;
          }
        }
        pos[i] = s.vertices[to].p;
        moved += pos[i] != s.vertices[i].p;
      }
    }
  }

  // (I2): vertices closer than tol to an edge they are not an end of, and
  // not within tol of its ends (that is (I1)'s business). Edges with an end
  // in a cluster wait for the next pass, as do vertices in one.
  struct Near {
    int v, e;
    double d;
  };
  std::vector<Near> near;
  {
    std::vector<int> stamp(nv, -1);
    for (int e = 0; e < int(s.edges.size()); ++e) {
      const SnapEdge& se = s.edges[e];
      if (!se.relevant || in_cluster[se.a] || in_cluster[se.b]) continue;
      const Vec2 a = s.vertices[se.a].p, b = s.vertices[se.b].p;
      grid.visit_segment(a, b, tol, [&](int v) {
        if (v == se.a || v == se.b || stamp[v] == e || in_cluster[v]) return;
        stamp[v] = e;
        const Vec2 p = s.vertices[v].p;
        const double d = distance_to_segment(p, a, b);
        if (d < tol && length(p - a) >= tol && length(p - b) >= tol) near.push_back({v, e, d});
      });
    }
  }
  std::vector<std::vector<Vec2>> inserted(s.edges.size());
  // Onto the boundary: the nearest boundary edge of each vertex that is not
  // on the boundary already.
  {
    std::vector<int> best(nv, -1);
    std::vector<double> best_d(nv, INFINITY);
    for (const Near& n : near)
      if (s.edges[n.e].boundary_pieces > 0 && s.vertices[n.v].cls >= kEndPoint &&
          n.d < best_d[n.v]) {
        best[n.v] = n.e;
        best_d[n.v] = n.d;
      }
    for (int v = 0; v < nv; ++v) {
      if (best[v] < 0) continue;
      const SnapEdge& se = s.edges[best[v]];
      const Vec2 a = s.vertices[se.a].p, b = s.vertices[se.b].p, ab = b - a;
      const double t = std::clamp(dot(s.vertices[v].p - a, ab) / dot(ab, ab), 0.0, 1.0);
      pos[v] = a + ab * t;
      pinned[v] = 1;
      inserted[best[v]].push_back(pos[v]);
      ++moved;
    }
  }
  // Critical edges rerouted through the vertices near them.
  std::size_t rerouted = 0;
  for (const Near& n : near)
    if (s.edges[n.e].boundary_pieces == 0) {
      inserted[n.e].push_back(pos[n.v]);
      pinned[n.v] = 1;
      ++rerouted;
    }
  if (moved == 0 && rerouted == 0 && !any_pair) return SnapResult::kClean;

  // New polylines: each piece from its (moved) start to its (moved) end,
  // through the pinned vertices on it and the points inserted into its
  // edges, in order along it.
  std::unordered_map<Vec2, int, PointHash> vertex_at;
  for (int i = 0; i < nv; ++i) vertex_at.emplace(s.vertices[i].p, i);
  auto mapped = [&](const Vec2& p) {
    auto it = vertex_at.find(p);
    return it == vertex_at.end() ? p : pos[it->second];
  };
  std::vector<std::vector<int>> piece_edges(pieces.size());
  for (int e = 0; e < int(s.edges.size()); ++e)
    if (s.edges[e].relevant)
      for (int piece : s.edges[e].pieces) piece_edges[piece].push_back(e);
  bool changed = false;
  for (std::size_t c = 0; c < curves.size(); ++c) {
    std::vector<Vec2> out;
    auto emit = [&](const Vec2& p) {
      if (out.empty() || out.back() != p) out.push_back(p);
    };
    for (int piece = first_piece[c]; piece < first_piece[c + 1]; ++piece) {
      const Piece& pc = pieces[piece];
      const Vec2 dir = pc.b - pc.a;
      auto param = [&](const Vec2& p) { return dot(p - pc.a, dir); };
      std::vector<std::pair<double, Vec2>> items;
      for (int e : piece_edges[piece]) {
        for (int v : {s.edges[e].a, s.edges[e].b})
          if (pinned[v] && s.vertices[v].p != pc.a && s.vertices[v].p != pc.b)
            items.emplace_back(param(s.vertices[v].p), pos[v]);
        for (const Vec2& q : inserted[e]) items.emplace_back(param(q), q);
      }
      std::sort(items.begin(), items.end(), [](const auto& x, const auto& y) {
        return std::tie(x.first, x.second.x, x.second.y) <
               std::tie(y.first, y.second.x, y.second.y);
      });
      emit(mapped(pc.a));
      for (const auto& item : items) emit(item.second);
      emit(mapped(pc.b));
    }
    if (out.size() < 2) out.clear();  // snapped to a point
    if (out != curves[c].points) {
      changed = true;
      curves[c].points = std::move(out);
    }
  }
  for (int k = 0; k < corner_count(); ++k) PENUMBRA_CHECK(!curves[k].points.empty());
  stats.snapped_points += moved + rerouted;
  return changed ? SnapResult::kChanged : SnapResult::kStuck;
}

}  // namespace penumbra::mesh::detail
