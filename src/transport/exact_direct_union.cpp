// The union umbra test of the exact direct light (exact_direct.cpp, the
// header comment; exact_direct_internal.h): the emitter minus the union of
// the projected hulls as convex pieces, exactly (lazy vertices) or in
// doubles.
#include <utility>

#include "transport/exact_direct_internal.h"
#include "util/check.h"

namespace penumbra::transport::backprojection {

namespace {

// Conservative bounds of a piece (the intervals of its lazy coordinates).
Box2 piece_box(const ConvexPiece& p) {
  Box2 b{INFINITY, INFINITY, -INFINITY, -INFINITY};
  for (const ExactPoint2& q : p) {
    const std::pair<double, double> ix = CGAL::to_interval(q.x()), iy = CGAL::to_interval(q.y());
    b.lo_x = std::min(b.lo_x, ix.first), b.hi_x = std::max(b.hi_x, ix.second);
    b.lo_y = std::min(b.lo_y, iy.first), b.hi_y = std::max(b.hi_y, iy.second);
  }
  return b;
}

}  // namespace

Cut cut_piece(const ConvexPiece& p, const ExactPoint2& a, const ExactPoint2& b, ConvexPiece& left,
              ConvexPiece& right, std::vector<CGAL::Orientation>& side) {
  side.clear();
  bool has_left = false, has_right = false;
  for (const ExactPoint2& q : p) {
    side.push_back(CGAL::orientation(a, b, q));
    has_left |= side.back() == CGAL::LEFT_TURN;
    has_right |= side.back() == CGAL::RIGHT_TURN;
  }
  if (!has_right) return Cut::kLeft;
  if (!has_left) return Cut::kRight;
  left.clear();
  right.clear();
  const ExactLine2 line(a, b);
  for (std::size_t i = 0; i < p.size(); ++i) {
    const std::size_t j = (i + 1) % p.size();
    if (side[i] != CGAL::RIGHT_TURN) left.push_back(p[i]);
    if (side[i] != CGAL::LEFT_TURN) right.push_back(p[i]);
    if ((side[i] == CGAL::LEFT_TURN && side[j] == CGAL::RIGHT_TURN) ||
        (side[i] == CGAL::RIGHT_TURN && side[j] == CGAL::LEFT_TURN)) {
      const auto hit = CGAL::intersection(ExactSegment2(p[i], p[j]), line);
      const ExactPoint2* point = hit ? boost::get<ExactPoint2>(&*hit) : nullptr;
      PENUMBRA_CHECK(point != nullptr);  // its ends are strictly on both sides
      left.push_back(*point);
      right.push_back(*point);
    }
  }
  return Cut::kBoth;
}

void subtract_hull(const ConvexPiece& p, const std::vector<ExactPoint2>& hull,
                   std::vector<ConvexPiece>& out) {
  ConvexPiece rest = p, inside, outside;
  std::vector<CGAL::Orientation> side;
  for (std::size_t e = 0; e < hull.size(); ++e) {
    switch (cut_piece(rest, hull[e], hull[(e + 1) % hull.size()], inside, outside, side)) {
      case Cut::kLeft:  // all of it on the hull's side of this edge
        break;
      case Cut::kRight:  // none of it inside the hull: all of it stays
        out.push_back(std::move(rest));
        return;
      case Cut::kBoth:
        out.push_back(outside);
        rest.swap(inside);
        break;
    }
  }
  // What is left of `rest` lies in the hull: subtracted.
}

void subtract_hull_doubles(const std::vector<Vec2>& p, const Vec2* hull, std::size_t count,
                           double eps, std::vector<std::vector<Vec2>>& out) {
  // The working polygons' buffers are kept between calls (one set per
  // thread): a back-projection in a penumbra calls this for every hull.
  thread_local std::vector<Vec2> rest, inside, outside;
  thread_local std::vector<double> dist;
  rest.assign(p.begin(), p.end());
  for (std::size_t e = 0; e < count; ++e) {
    const Vec2 a = hull[e], d = hull[(e + 1) % count] - a;
    const double len = length(d);
    if (!(len > 0)) continue;
    dist.clear();
    bool has_left = false, has_right = false;
    for (const Vec2& q : rest) {
      dist.push_back(cross(d, q - a) / len);  // > 0: left, inside the hull's side
      has_left |= dist.back() > eps;
      has_right |= dist.back() < -eps;
    }
    if (!has_right) continue;
    if (!has_left) {
      out.push_back(rest);
      return;
    }
    inside.clear();
    outside.clear();
    for (std::size_t i = 0; i < rest.size(); ++i) {
      const std::size_t j = (i + 1) % rest.size();
      const double di = dist[i], dj = dist[j];
      if (di >= -eps) inside.push_back(rest[i]);
      if (di <= eps) outside.push_back(rest[i]);
      if ((di > eps && dj < -eps) || (di < -eps && dj > eps)) {
        const Vec2 q = rest[i] + (rest[j] - rest[i]) * (di / (di - dj));
        inside.push_back(q);
        outside.push_back(q);
      }
    }
    if (outside.size() >= 3) out.push_back(outside);
    rest.swap(inside);
    if (rest.size() < 3) return;
  }
}

std::vector<Vec2> exactly_convex_ccw(const std::vector<Vec2>& poly) {
  std::vector<Vec2> p;
  for (const Vec2& q : poly)
    if (p.empty() || !(p.back().x == q.x && p.back().y == q.y)) p.push_back(q);
  while (p.size() > 1 && p.front().x == p.back().x && p.front().y == p.back().y) p.pop_back();
  if (p.size() < 3) return {};
  bool left = false, right = false;
  for (std::size_t i = 0; i < p.size(); ++i) {
    const Vec2& a = p[i];
    const Vec2& b = p[(i + 1) % p.size()];
    const Vec2& c = p[(i + 2) % p.size()];
    const CGAL::Orientation o = CGAL::orientation(
        FilteredPoint2(a.x, a.y), FilteredPoint2(b.x, b.y), FilteredPoint2(c.x, c.y));
    left |= o == CGAL::LEFT_TURN;
    right |= o == CGAL::RIGHT_TURN;
  }
  if (left == right) return {};  // both turns (not convex) or none (no area)
  if (right) std::reverse(p.begin(), p.end());
  return p;
}

bool union_covers(std::vector<ConvexPiece> left, const std::vector<std::vector<ExactPoint2>>& hulls,
                  const std::vector<Box2>& hull_boxes) {
  std::vector<ConvexPiece> next;
  for (std::size_t h = 0; h < hulls.size() && !left.empty(); ++h) {
    next.clear();
    for (ConvexPiece& p : left) {
      if (disjoint(piece_box(p), hull_boxes[h])) {
        next.push_back(std::move(p));  // no interior in common
        continue;
      }
      subtract_hull(p, hulls[h], next);
    }
    left.swap(next);
    if (left.size() > kMaxUnionPieces) return false;
  }
  return left.empty();
}

}  // namespace penumbra::transport::backprojection
