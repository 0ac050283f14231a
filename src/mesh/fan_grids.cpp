// The polar grids at a face's fan apices (face_mesher_internal.h,
// kFanSectorDegrees; docs/architecture.md, "The fan grid"): FaceMesher::add_fan_curves.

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

namespace penumbra::mesh::detail {

// Where the EEE polyline that leaves `apex` with segment `first` (its pieces
// share `curve` and their ends bit for bit) is first `radius` from the apex;
// its last point if it ends nearer.
Vec2 FaceMesher::point_on_polyline(const CriticalSegment& first, const Vec2& apex, double radius) const {
  const CriticalSegment* s = &first;
  Vec2 from = length(first.a - apex) <= length(first.b - apex) ? first.a : first.b;
  for (std::size_t step = 0; step <= segments.size(); ++step) {
    const Vec2 to = (s->a.x == from.x && s->a.y == from.y) ? s->b : s->a;
    if (length(to - apex) >= radius) {
      // The circle's crossing on from-to (from is inside it).
      const Vec2 d = to - from, w = from - apex;
      const double a = dot(d, d), b = dot(w, d), c = dot(w, w) - radius * radius;
      const double t = (-b + std::sqrt(std::max(0.0, b * b - a * c))) / a;
      return from + d * std::clamp(t, 0.0, 1.0);
    }
    const CriticalSegment* next = nullptr;
    for (const CriticalSegment* z : segments)
      if (z != s && z->kind == s->kind && z->curve == s->curve &&
          ((z->a.x == to.x && z->a.y == to.y) || (z->b.x == to.x && z->b.y == to.y))) {
        next = z;
        break;
      }
    if (!next) return to;
    s = next;
    from = to;
  }
  return from;
}

void FaceMesher::add_fan_curves() {
  if (max_edge <= 0) return;
  const double near = 16 * tol;  // an end on a curve: snap_to_contacts put it there
  struct Direction {
    double angle;
    Vec2 unit;
    bool degree_two;
    // The EEE polyline (discontinuity/eee.h) leaving the apex this way, or
    // null: a side that bends, which the rings must end on.
    const CriticalSegment* polyline = nullptr;
  };
  // Apices: a corner of the degree-0 curves (two of them end there and
  // none goes on straight: the contact outline of an object standing on
  // the face turns there, at the foot of its edge), or the free end of one
  // (the foot of a panel standing on the face: its contact line ends at
  // the foot of its edge), at which two or more curves of degree 1 or 2
  // end, one of them of degree 2. Where a shadow
  // edge meets a straight degree-0 curve (a T-junction, or the point
  // between two pieces of one line) the light on either side has a
  // limit: no fan. Ends are found through a list sorted by x, so a face
  // with many curves costs O(n log n) here, and one without degree-0
  // curves nothing.
  struct End {
    double x;
    int segment;  // index into segments
    bool first;   // its end a (else b)
  };
  std::vector<End> ends;
  bool any_jump = false;
  for (std::size_t i = 0; i < segments.size(); ++i) {
    any_jump = any_jump || segments[i]->degree == 0;
    ends.push_back({segments[i]->a.x, int(i), true});
    ends.push_back({segments[i]->b.x, int(i), false});
  }
  if (!any_jump) return;
  std::sort(ends.begin(), ends.end(), [](const End& p, const End& q) {
    return p.x < q.x || (p.x == q.x && (p.segment < q.segment || (p.segment == q.segment && p.first > q.first)));
  });
  // Calls visit(segment, its end at p?, the other end) for every segment
  // with an end within `near` of p.
  auto for_each_end_at = [&](const Vec2& p, auto&& visit) {
    auto it = std::lower_bound(ends.begin(), ends.end(), p.x - near,
                               [](const End& e, double x) { return e.x < x; });
    for (; it != ends.end() && it->x <= p.x + near; ++it) {
      const CriticalSegment* z = segments[std::size_t(it->segment)];
      const Vec2& here = it->first ? z->a : z->b;
      if (length(here - p) <= near) visit(*z, it->first ? z->b : z->a);
    }
  };
  std::vector<Vec2> apices;
  std::vector<double> reaches;  // per apex: its grid's radius
  for (const End& e : ends) {
    const CriticalSegment* s0 = segments[std::size_t(e.segment)];
    if (s0->degree != 0) continue;
    const Vec2 p = e.first ? s0->a : s0->b;
    std::vector<Vec2> jumps;  // unit directions of the degree-0 curves from p
    int ending = 0, ending_two = 0;
    for_each_end_at(p, [&](const CriticalSegment& z, const Vec2& other) {
      const double len = length(other - p);
      if (!(len > near)) return;
      if (z.degree == 0) {
        jumps.push_back((other - p) * (1 / len));
      } else {
        ++ending;
        ending_two += z.degree == 2;
      }
    });
    if (jumps.empty() || ending < 2 || ending_two < 1) continue;
    // The grid stays within half the shortest degree-0 curve from p (the
    // object's own outline), so that it does not reach other objects.
    double reach = kFanRadius * max_edge;
    for_each_end_at(p, [&](const CriticalSegment& z, const Vec2& other) {
      if (z.degree == 0) reach = std::min(reach, 0.5 * length(other - p));
    });
    bool straight = false;
    for (std::size_t i = 0; i < jumps.size(); ++i)
      for (std::size_t j = 0; j < i; ++j) straight = straight || dot(jumps[i], jumps[j]) < -1 + 1e-12;
    if (straight) continue;
    // In order of x: a point found before is among the last ones.
    bool known = false;
    for (auto q = apices.rbegin(); q != apices.rend() && q->x >= p.x - near && !known; ++q)
      known = length(*q - p) <= near;
    if (!known) {
      apices.push_back(p);
      reaches.push_back(reach);
    }
  }
  const double pi = std::acos(-1.0);
  for (std::size_t a = 0; a < apices.size(); ++a) {
    const Vec2& apex = apices[a];
    const double radius = reaches[a];
    std::vector<Direction> dirs;
    auto add = [&](const Vec2& towards, bool degree_two, const CriticalSegment* polyline = nullptr) {
      const Vec2 d = towards - apex;
      const double len = length(d);
      if (!(len > near)) return;
      dirs.push_back({std::atan2(d.y, d.x), d * (1 / len), degree_two, polyline});
    };
    for_each_end_at(apex, [&](const CriticalSegment& z, const Vec2& other) {
      add(other, z.degree == 2, z.kind == discontinuity::CurveKind::kEEE ? &z : nullptr);
    });
    const int n = corner_count();
    for (int k = 0; k < n; ++k) {
      const Vec2 &a = face.local[k], &b = face.local[(k + 1) % n];
      if (distance_to_segment(apex, a, b) > near) continue;
      add(a, false);
      add(b, false);
    }
    if (dirs.size() < 2) continue;
    std::sort(dirs.begin(), dirs.end(),
              [](const Direction& x, const Direction& y) { return x.angle < y.angle; });
    // Coincident curves (to 1e-9 rad): one side, of degree 2 if any is.
    std::vector<Direction> sides;
    for (const Direction& d : dirs) {
      if (!sides.empty() && d.angle - sides.back().angle < 1e-9) {
        sides.back().degree_two = sides.back().degree_two || d.degree_two;
        if (!sides.back().polyline) sides.back().polyline = d.polyline;
        continue;
      }
      sides.push_back(d);
    }
    if (sides.size() > 1 && sides.front().angle + 2 * pi - sides.back().angle < 1e-9) {
      sides.front().degree_two = sides.front().degree_two || sides.back().degree_two;
      sides.pop_back();
    }
    if (sides.size() < 2) continue;
    for (std::size_t i = 0; i < sides.size(); ++i) {
      const Direction& lo = sides[i];
      const Direction& hi = sides[(i + 1) % sides.size()];
      if (!lo.degree_two && !hi.degree_two) continue;
      double gap = hi.angle - lo.angle;
      if (gap <= 0) gap += 2 * pi;
      if (gap >= pi) continue;  // no fan: a straight curve through the apex on one side
      // Inside the face only (the apex may be on its boundary).
      const Vec2 mid = apex + (lo.unit + hi.unit) * (0.25 * radius / std::max(1e-3, length(lo.unit + hi.unit)));
      if (!point_in_polygon(face.local, mid)) continue;
      const int sectors = int(std::ceil(gap / (kFanSectorDegrees * pi / 180) - 1e-9));
      // An angle narrower than a sector needs no ray; it gets the rings
      // only when a side bends (an EEE polyline), so that no element
      // reaches along it from the apex past the innermost ring.
      if (sectors < 2 && !lo.polyline && !hi.polyline) continue;
      std::vector<Vec2> units{lo.unit};
      for (int j = 1; j < sectors; ++j) {
        const double t = lo.angle + gap * j / sectors;
        units.push_back(Vec2(std::cos(t), std::sin(t)));
      }
      units.push_back(hi.unit);
      // Rays (the sides are curves already), from the innermost ring out.
      for (int j = 1; j < sectors; ++j) {
        Curve c;
        c.degree = kFanDegree;
        c.points.push_back(apex);
        for (int r = kFanRings - 1; r >= 0; --r) c.points.push_back(apex + units[j] * std::ldexp(radius, -r));
        curves.push_back(std::move(c));
      }
      for (int r = 0; r < kFanRings; ++r) {
        Curve c;
        c.degree = kFanDegree;
        const double at = std::ldexp(radius, -r);
        for (std::size_t k = 0; k < units.size(); ++k) {
          const CriticalSegment* bend = k == 0 ? lo.polyline : (k + 1 == units.size() ? hi.polyline : nullptr);
          c.points.push_back(bend ? point_on_polyline(*bend, apex, at) : apex + units[k] * at);
        }
        // A ring whose ends met (a polyline shorter than the radius that
        // ends on the other side) draws nothing.
        c.points.erase(std::unique(c.points.begin(), c.points.end(),
                                   [](const Vec2& p, const Vec2& q) { return p.x == q.x && p.y == q.y; }),
                       c.points.end());
        if (c.points.size() >= 2) curves.push_back(std::move(c));
      }
    }
  }
}

}  // namespace penumbra::mesh::detail
