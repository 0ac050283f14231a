// Receiver clustering for the hierarchical operator (hierarchical_internal.h,
// ReceiverGroup): the collocation points of one small planar node walk the
// top of the hierarchy together.
//
// A point's walk spends most of its visits and rays on what is far from it:
// nodes in other rooms, hidden behind walls, and far nodes it links. Points
// close together on one face see the far part of the scene alike, so their
// group decides it once:
//  - a node that one face hides from every point of the group (the segments
//    from the points' rectangle to the node's box all cross the face's
//    plane inside it: polygon_hidden_by_polygon) is dropped for all;
//  - a node small enough to link from every point (its radius at most the
//    ratio times the distance from the group's sphere), wholly in front of
//    the face and facing every point, is traced with shared rays from the
//    group's points to the node: all of them free, and each point links it
//    with its own exact factor and visible fraction 1; all blocked, and it
//    is dropped for all;
//  - everything else (the near field, nodes larger than the group that can
//    be opened for it, nodes seen partly or from some points only) is left
//    to each point's own walk, which starts from those nodes and decides
//    them exactly as it always did.
// So a point's row differs from its own walk's only where the group's rays
// were unanimous: the links they found free carry v = 1, the nodes they
// found blocked nothing. A group of many points shares one walk of the top
// of the tree, so the far field's cost is divided among its points (Smits,
// Arvo and Greenberg 1994 and Sillion 1995 cluster receivers as well as
// sources; here the receiver clusters stop at small planar nodes, so every
// point keeps its own exact factor and near field). Groups come in two
// levels: the outer groups (walls, floors: kOuterGroupElements) walk
// first, and the groups inside each start from what it left.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "geometry/lambert.h"
#include "geometry/polygon2_cgal.h"
#include "transport/hierarchical_internal.h"
#include "transport/kernel_internal.h"
#include "util/check.h"
#include "util/rng.h"

namespace penumbra::transport::detail {

namespace {

// Shared rays of a group's link: this many times the strata a point would
// trace, spread over the group's points. Unanimous answers are taken for
// every point, so more rays than one point's make a missed partial
// occluder less likely. 8 against 4 and 16: what more rays save in factor
// found blocked, set against their CPU time on the generated offices
// (docs/tolerances.md, "Unknowns and transport").
constexpr int kGroupRays = 8;

// A group decides a link by its rays only while its radius is at most this
// fraction of the link ratio times the node's distance, so that the
// points see the node from nearly one direction. With the bound the
// Cornell box's solutions are closer to the dense transport's, and a
// generated office's group links miss fewer occluders, for a little more
// CPU time (docs/tolerances.md, "Unknowns and transport").
constexpr double kGroupReach = 0.5;

}  // namespace

namespace {

// One level of groups: the first planar node of at most `elements` elements
// down every branch of the tree.
std::vector<ReceiverGroup> groups_of(const scene::Scene& s, const Hierarchy& h, const std::vector<Vec3>& point,
                                     const std::vector<int>& face, const std::vector<int>& row_element,
                                     int elements) {
  std::vector<int> group_of(h.order.size(), -1);  // per element
  std::vector<int> roots;
  if (!h.nodes.empty()) {
    std::vector<int> stack{0};
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      const Hierarchy::Node& node = h.nodes[std::size_t(b)];
      if (node.face >= 0 && node.end - node.begin <= elements) {
        for (int k = node.begin; k < node.end; ++k) group_of[std::size_t(h.order[std::size_t(k)])] = int(roots.size());
        roots.push_back(b);
        continue;
      }
      stack.push_back(node.child[1]);
      stack.push_back(node.child[0]);
    }
  }
  std::vector<ReceiverGroup> groups(roots.size());
  for (std::size_t i = 0; i < point.size(); ++i) {
    if (row_element[i] < 0) continue;  // on no element of its face: walks alone
    const int g = group_of[std::size_t(row_element[i])];
    groups[std::size_t(g)].rows.push_back(int(i));
  }
  // Each group's points in the tree's order of their elements (which the
  // median splits keep together in space), so that rays taken from points
  // spread along the list spread over the group.
  std::vector<int> rank(h.order.size());
  for (std::size_t k = 0; k < h.order.size(); ++k) rank[std::size_t(h.order[k])] = int(k);
  for (ReceiverGroup& group : groups)
    std::sort(group.rows.begin(), group.rows.end(), [&](int a, int b) {
      const int ra = rank[std::size_t(row_element[std::size_t(a)])], rb = rank[std::size_t(row_element[std::size_t(b)])];
      return ra < rb || (ra == rb && a < b);
    });
  std::vector<ReceiverGroup> out;
  out.reserve(groups.size());
  for (std::size_t g = 0; g < groups.size(); ++g) {
    ReceiverGroup& group = groups[g];
    if (group.rows.empty()) continue;
    group.face = h.nodes[std::size_t(roots[g])].face;
    const scene::Face& f = s.faces[std::size_t(group.face)];
    group.normal = f.normal;
    Vec2 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    Vec2 hi{-lo.x, -lo.y};
    double height = 0;
    group.low = std::numeric_limits<double>::infinity();
    group.high = -group.low;
    for (int i : group.rows) {
      PENUMBRA_CHECK_EQ(face[std::size_t(i)], group.face);
      const Vec3& x = point[std::size_t(i)];
      const Vec2 q = f.frame.to_local(x);
      lo = {std::min(lo.x, q.x), std::min(lo.y, q.y)};
      hi = {std::max(hi.x, q.x), std::max(hi.y, q.y)};
      height += f.frame.height(x);
      group.low = std::min(group.low, dot(group.normal, x));
      group.high = std::max(group.high, dot(group.normal, x));
    }
    // The rectangle on the points' mean plane (their heights above the
    // face's plane are rounding).
    height /= double(group.rows.size());
    const Vec3 up = f.frame.n * height;
    group.corners = {f.frame.to_world(lo) + up, f.frame.to_world({hi.x, lo.y}) + up,
                     f.frame.to_world(hi) + up, f.frame.to_world({lo.x, hi.y}) + up};
    group.centre = f.frame.to_world((lo + hi) * 0.5) + up;
    for (int i : group.rows)
      group.radius = std::max(group.radius, length(point[std::size_t(i)] - group.centre));
    out.push_back(std::move(group));
  }
  return out;
}

}  // namespace

ReceiverGroups receiver_groups(const scene::Scene& s, const Hierarchy& h, const std::vector<Vec3>& point,
                               const std::vector<int>& face, const std::vector<int>& row_element) {
  ReceiverGroups out;
  out.inner = groups_of(s, h, point, face, row_element, kGroupElements);
  out.outer = groups_of(s, h, point, face, row_element, kOuterGroupElements);
  out.group_of_row.assign(point.size(), -1);
  for (std::size_t g = 0; g < out.inner.size(); ++g)
    for (int i : out.inner[g].rows) out.group_of_row[std::size_t(i)] = int(g);
  // A group's node lies inside its outer group's (the first node of at most
  // kOuterGroupElements down its branch holds the first of kGroupElements),
  // so its first point tells which.
  std::vector<int> outer_of_row(point.size(), -1);
  for (std::size_t q = 0; q < out.outer.size(); ++q)
    for (int i : out.outer[q].rows) outer_of_row[std::size_t(i)] = int(q);
  out.inner_of.resize(out.outer.size());
  for (std::size_t g = 0; g < out.inner.size(); ++g) {
    const int q = outer_of_row[std::size_t(out.inner[g].rows[0])];
    out.outer_of.push_back(q);
    out.inner_of[std::size_t(q)].push_back(int(g));
  }
  return out;
}

GroupVisit Walker::classify_group(const ReceiverGroup& g, const Hierarchy::Node& node, int b) const {
  if (node.face == g.face) return GroupVisit::kSkip;  // coplanar: no exchange
  // The box's extent along the face's normal against the lowest point for
  // "behind every point", the highest for "in front of every point" (the
  // points lie on one plane to rounding).
  const double mid = dot(g.normal, box_centre(node.box)), spread = half_extent(node.box, g.normal);
  if (mid + spread - g.low <= slack) return GroupVisit::kSkip;  // all behind the plane
  const bool in_front = mid - spread - g.high >= -slack;
  const double distance = length(g.centre - node.centroid);
  bool facing;
  if (node.face >= 0) {
    // Every point in front of the node's plane, or none of them, or some.
    const scene::Face& f = scene.faces[std::size_t(node.face)];
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& c : g.corners) {
      const double side = dot(f.normal, c - f.vertices[0]);
      lo = std::min(lo, side);
      hi = std::max(hi, side);
    }
    // The points lie within high - low of the rectangle's plane.
    const double thick = g.high - g.low;
    if (hi + thick <= slack) return GroupVisit::kSkip;
    if (lo - thick <= slack) return GroupVisit::kDefer;
    facing = true;
  } else {
    // The cone test with the group's sphere: every direction from a point
    // of the node to a point of the group lies within asin((r_b + r_g) / D)
    // of the direction between the centres.
    const ConeSide side = cone_side(node, g.centre - node.centroid, distance, node.radius + g.radius);
    if (side == ConeSide::kAway) return GroupVisit::kSkip;
    facing = side == ConeSide::kToward;
  }
  if (node.child[0] < 0) return GroupVisit::kDefer;  // the near field is each point's
  if (facing && in_front && node.radius <= ratio(b) * (distance - g.radius) &&
      g.radius <= kGroupReach * ratio(b) * distance)
    return GroupVisit::kLink;
  // Larger than the group: its children may be decided for all. Smaller:
  // the points differ too much in how they see it.
  return node.radius > g.radius ? GroupVisit::kOpen : GroupVisit::kDefer;
}

bool Walker::hidden_from_group(const ReceiverGroup& g, const Hierarchy::Node& node,
                               std::array<int, kOccluderCache>& occluders, std::uint64_t& rays_used) const {
  std::array<Vec3, 8> corner;
  for (int k = 0; k < 8; ++k) corner[std::size_t(k)] = node.box.corner(k);
  auto hides = [&](int f) {
    const scene::Face& face = scene.faces[std::size_t(f)];
    return polygon_hidden_by_polygon(g.corners, corner, face.frame, face.local, margin);
  };
  for (int k = 0; k < kOccluderCache && occluders[std::size_t(k)] >= 0; ++k) {
    if (!hides(occluders[std::size_t(k)])) continue;
    std::rotate(occluders.begin(), occluders.begin() + k, occluders.begin() + k + 1);
    return true;
  }
  if (node.end - node.begin < kRayTestElements) return false;
  const Vec3 origin = g.centre + g.normal * margin;
  const Vec3 d = box_centre(node.box) - origin;
  const double dist = length(d);
  if (!(dist > 2 * margin)) return false;
  const Vec3 dir = d / dist;
  ++rays_used;
  const raytrace::Hit hit = rays.intersect(origin, dir, dist);
  if (!hit.found || hit.face == g.face || !hides(hit.face)) return false;
  std::rotate(occluders.begin(), occluders.end() - 1, occluders.end());
  occluders[0] = hit.face;
  return true;
}

GroupWalk RowBuilder::walk_group(const ReceiverGroup& g, int index, const std::vector<Receiver>& receivers,
                                 const Walker& walker, const ContributionScale* scale,
                                 const GroupWalk* from) const {
  raytrace::set_ray_thread_flags();
  Rng rng(Rng::mix(0x5BD1E9955BD1E995ULL ^ o.seed) ^ Rng::mix(std::uint64_t(index) + 1));
  GroupWalk out;
  std::array<int, kOccluderCache> occluders;
  occluders.fill(-1);
  const std::size_t points = g.rows.size();
  std::vector<int> stack{0};
  if (from) {
    // What the enclosing group decided holds for this one's points.
    out.links = from->links;
    occluders = from->occluders;
    stack.assign(from->start.rbegin(), from->start.rend());
  }
  while (!stack.empty()) {
    const int b = stack.back();
    stack.pop_back();
    const Hierarchy::Node& node = h.nodes[std::size_t(b)];
    const GroupVisit visit = walker.classify_group(g, node, b);
    if (visit == GroupVisit::kSkip) continue;
    if (walker.hidden_from_group(g, node, occluders, out.rays)) {
      ++out.hidden;
      continue;
    }
    if (visit == GroupVisit::kOpen) {
      stack.push_back(node.child[1]);
      stack.push_back(node.child[0]);
      continue;
    }
    if (visit == GroupVisit::kDefer) {
      out.start.push_back(b);
      continue;
    }
    // Shared rays: the strata a point at the group's centre would trace,
    // kGroupRays times over, the points taken in turn.
    const double f = node_factor(g.centre, g.normal, node);
    const int strata = fixed_strata ? fixed_strata
                                    : adaptive_strata(scale ? f * double(scale->node_weight[std::size_t(b)]) : f);
    const int m = kGroupRays * strata * strata;
    int seen = 0, free = 0;
    for (int q = 0; q < m; ++q) {
      // Spread along the points (in the tree's order, so over the group),
      // each taken in turn if there are fewer points than rays.
      const std::size_t which = std::size_t(m) <= points
                                    ? (std::size_t(2 * q + 1) * points) / std::size_t(2 * m)
                                    : std::size_t(q) % points;
      const Receiver& r = receivers[std::size_t(g.rows[which])];
      int e = 0;
      const Vec3 y = sample_node(node, q, m, rng, e);
      ++out.rays;
      if (kernel_weight(r.x, r.n, y, h.element_normal[std::size_t(e)]) == 0) continue;
      ++seen;
      if (!rays.occluded(r.x, y, r.face, mesh.elements[std::size_t(e)].face)) ++free;
    }
    if (seen > 0 && free == seen) out.links.push_back(b);
    else if (seen > 0 && free == 0) ++out.hidden;
    else out.start.push_back(b);
  }
  out.occluders = occluders;
  return out;
}

std::optional<GroupWalk> RowBuilder::walk_outer(const ReceiverGroups& groups, int q,
                                                const std::vector<Receiver>& receivers, const Walker& walker,
                                                const ContributionScale* scale) const {
  if (groups.inner_of[std::size_t(q)].size() < 2) return std::nullopt;
  // Seeded apart from the inner groups.
  return walk_group(groups.outer[std::size_t(q)], int(groups.inner.size()) + q, receivers, walker, scale);
}

GroupWalk RowBuilder::walk_in_outer(const ReceiverGroups& groups, int g, const std::vector<Receiver>& receivers,
                                    const Walker& walker, const ContributionScale* scale) const {
  const std::optional<GroupWalk> outer = walk_outer(groups, groups.outer_of[std::size_t(g)], receivers, walker, scale);
  return walk_group(groups.inner[std::size_t(g)], g, receivers, walker, scale, outer ? &*outer : nullptr);
}

}  // namespace penumbra::transport::detail
