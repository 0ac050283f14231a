// What the hierarchical transport's files (hierarchical.cpp, the operator
// and the gathers at other points; hierarchy_tree.cpp, the tree over the
// elements; hierarchical_walk.cpp, a point's walk and its row) share with
// each other and with their tests. Internal to the transport module.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "basis/dofs.h"
#include "geometry/polygon2_cgal.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "transport/hierarchical.h"
#include "transport/transport.h"

namespace penumbra::transport::detail {


// The most a faint node's link tolerance is widened.
constexpr double kMaxReach = 2;

// The factor on the link tolerance of a node whose estimated reflected
// radiosity R^ is `ratio` times the scene's reference R_ref
// (hierarchical_internal.h, "Contribution-weighted refinement"):
// (R_ref / R^)^(1/4), which keeps the node's error at that of a node of
// R_ref, clamped to [1, kMaxReach]; kMaxReach where it reflects nothing
// (ratio 0).
double faint_node_reach(double ratio);

// The hierarchy over the mesh's elements (its tree only if `with_tree`):
// what the operator and the gathers at other points walk
// (hierarchy_tree.cpp).
std::shared_ptr<Hierarchy> build_hierarchy(const scene::Scene& s, const mesh::Mesh& mesh,
                                           const basis::Dofs* dofs, bool with_tree);

// One collocation point's walk of the hierarchy.
struct Receiver {
  Vec3 x, n;
  int face = -1;
};

// What the walk decides for a node.
enum class Visit { kSkip, kLink, kNear, kOpen };

// Faces that hid a node from the current point, most recent first: the
// nodes behind one wall are tried against it before a ray looks for
// another occluder.
constexpr int kOccluderCache = 4;

// Receiver clustering (receiver_groups.cpp): the collocation points of one
// planar node of at most kGroupElements elements walk the top of the
// hierarchy once, together. A node wholly visible from all of them becomes
// a link of each (its own exact factor, no rays of its own), one hidden
// from all of them is dropped for all, and each point's own walk starts
// from the nodes left (the near field, and nodes seen partly or from some
// points only).
struct ReceiverGroup {
  int face = -1;
  Vec3 normal;
  std::vector<int> rows;        // its collocation points
  std::array<Vec3, 4> corners;  // of the points' bounding rectangle in the face's frame
  Vec3 centre;                  // of that rectangle, on the points' mean plane
  double radius = 0;            // of the sphere about `centre` holding the points
  double low = 0, high = 0;     // the least and greatest of normal . x over its points x
};

// The largest group (elements of one planar node).
constexpr int kGroupElements = 16;

// What a group's walk decides for a node: as Visit, and kDefer: left to
// each point's own walk (the near field is always each point's own).
enum class GroupVisit { kSkip, kLink, kOpen, kDefer };

// A group's walk: the nodes its points link without rays of their own, the
// nodes their own walks start from, and what it cost.
struct GroupWalk {
  std::vector<int> links, start;
  std::uint64_t hidden = 0, rays = 0;  // nodes dropped, rays traced
  std::array<int, kOccluderCache> occluders{-1, -1, -1, -1};  // the faces that hid nodes last
};

// Both levels of receiver groups over the rows (receiver_groups).
struct ReceiverGroups {
  std::vector<ReceiverGroup> inner, outer;
  std::vector<int> outer_of;               // per inner group, the outer group holding it
  std::vector<std::vector<int>> inner_of;  // per outer group, its inner groups
  std::vector<int> group_of_row;           // per row, its inner group, -1 for none
};


// Nodes of at least this many elements look for an occluder with a ray of
// their own: the size, of those measured on the generated 1,000-face
// office, that spent the fewest closest-hit rays and took the least time
// (docs/tolerances.md, "Unknowns and transport").
constexpr int kRayTestElements = 64;

// The box's centre, and its half extent along the unit vector n: the box
// lies within that of its centre's height along n.
inline Vec3 box_centre(const Bounds3& box) { return (box.lo + box.hi) * 0.5; }
inline double half_extent(const Bounds3& box, const Vec3& n) {
  const Vec3 half = box.diagonal() * 0.5;
  return std::abs(n.x) * half.x + std::abs(n.y) * half.y + std::abs(n.z) * half.z;
}

// How a cluster's elements face the points within `radius` (at least the
// node's own) of the direction `to` (length `distance`) from its centroid:
// all away, all toward them, or either. The angle a between the node's
// normal cone axis and `to` against theta = half-angle + s, s = asin(radius
// / distance) the angular radius: all elements face away if a >= pi/2 +
// theta, all face the points if a < pi/2 - theta. Compared as cosines (cos
// a = axis . to / distance), with sin theta and cos theta from the node's
// stored sine and cosine of its half-angle: no inverse trigonometry. Either,
// when the points may lie within the node's sphere.
enum class ConeSide { kAway, kToward, kEither };
inline ConeSide cone_side(const Hierarchy::Node& node, const Vec3& to, double distance, double radius) {
  if (!(distance > radius)) return ConeSide::kEither;
  const double sin_s = std::min(1.0, radius / distance);
  const double cos_s = std::sqrt(std::max(0.0, 1 - sin_s * sin_s));
  const double sin_t = node.sin_half * cos_s + node.cos_half * sin_s;
  const double cos_t = node.cos_half * cos_s - node.sin_half * sin_s;
  const double cos_a = dot(node.axis, to) / distance;
  const bool acute = cos_t >= 0 && sin_t >= 0;  // theta <= pi/2
  if (acute && cos_a <= -sin_t) return ConeSide::kAway;
  return acute && cos_t > 0 && cos_a > sin_t ? ConeSide::kToward : ConeSide::kEither;
}

class Walker {
 public:
  Walker(const scene::Scene& s, const Hierarchy& h, const raytrace::RayScene& rays, double tolerance,
         const std::vector<float>* reach)
      : scene(s),
        h(h),
        rays(rays),
        tolerance(tolerance),
        reach(reach),
        slack(1e-9 * s.diameter()),
        margin(4 * rays.epsilon()) {}

  // Calls link(b) for the nodes kept as links and near(e) for the elements
  // integrated exactly, in a fixed order. Nodes that one face hides whole
  // from the point (box_hidden_by_polygon) are dropped with their subtree:
  // every shadow ray to them would be blocked, so they would add nothing.
  // Counts the nodes dropped so and the rays that looked for occluders.
  struct Counts {
    std::uint64_t hidden = 0, rays = 0;
  };
  // The largest ratio of radius to distance at which node b is linked: the
  // tolerance, widened for nodes whose light is faint (contribution_scale).
  double ratio(int b) const { return reach ? tolerance * double((*reach)[std::size_t(b)]) : tolerance; }

  // The walk starts from the root, or from the nodes `start` (a group's
  // walk left them) in their order.
  // `hiders`, if given, are the faces to try first (a group's last).
  template <class OnLink, class OnNear>
  Counts walk(const Receiver& r, const std::vector<int>* start, const std::array<int, kOccluderCache>* hiders,
              OnLink&& link, OnNear&& near) const {
    std::vector<int> stack = start ? std::vector<int>(start->rbegin(), start->rend()) : std::vector<int>{0};
    std::array<int, kOccluderCache> occluders;
    if (hiders) occluders = *hiders;
    else occluders.fill(-1);
    Counts counts;
    while (!stack.empty()) {
      const int b = stack.back();
      stack.pop_back();
      const Hierarchy::Node& node = h.nodes[std::size_t(b)];
      const Visit visit = classify(r, node, b);
      if (visit != Visit::kSkip && is_hidden(r, node, occluders, counts.rays)) {
        ++counts.hidden;
        continue;
      }
      switch (visit) {
        case Visit::kSkip:
          break;
        case Visit::kLink:
          if (!link(b)) {  // refused: partly visible and still large
            stack.push_back(node.child[1]);
            stack.push_back(node.child[0]);
          }
          break;
        case Visit::kNear:
          near(h.order[std::size_t(node.begin)]);
          break;
        case Visit::kOpen:
          stack.push_back(node.child[1]);
          stack.push_back(node.child[0]);
          break;
      }
    }
    return counts;
  }

  // A group's walk (receiver_groups.cpp): the decision for node b, and
  // whether one face hides the node's box from every point of the group.
  GroupVisit classify_group(const ReceiverGroup& g, const Hierarchy::Node& node, int b) const;
  bool hidden_from_group(const ReceiverGroup& g, const Hierarchy::Node& node,
                         std::array<int, kOccluderCache>& occluders, std::uint64_t& rays_used) const;

 private:
  // Is the node's box hidden whole from r by one face? The faces that hid
  // earlier nodes are tried first, then the face a ray from r towards the
  // box's centre hits first (if it is not the node's own).
  bool is_hidden(const Receiver& r, const Hierarchy::Node& node,
                 std::array<int, kOccluderCache>& occluders, std::uint64_t& rays_used) const {
    auto hides = [&](int f) {
      const scene::Face& face = scene.faces[std::size_t(f)];
      return box_hidden_by_polygon(r.x, node.box, face.frame, face.local, margin);
    };
    for (int k = 0; k < kOccluderCache && occluders[std::size_t(k)] >= 0; ++k) {
      if (!hides(occluders[std::size_t(k)])) continue;
      std::rotate(occluders.begin(), occluders.begin() + k, occluders.begin() + k + 1);
      return true;
    }
    // A small node costs few rays of its own, not many more than looking
    // for its occluder would: only the faces already found are tried on it.
    if (node.end - node.begin < kRayTestElements) return false;
    const Vec3 centre = (node.box.lo + node.box.hi) * 0.5;
    const Vec3 d = centre - r.x;
    const double dist = length(d);
    if (!(dist > 2 * margin)) return false;
    const Vec3 dir = d / dist;
    ++rays_used;
    const raytrace::Hit hit = rays.intersect(r.x + dir * margin, dir, dist);
    if (!hit.found || hit.face == r.face || !hides(hit.face)) return false;
    std::rotate(occluders.begin(), occluders.end() - 1, occluders.end());
    occluders[0] = hit.face;
    return true;
  }

  Visit classify(const Receiver& r, const Hierarchy::Node& node, int b) const {
    if (r.face >= 0 && node.face == r.face) return Visit::kSkip;  // coplanar: no exchange
    // The box's extent along the receiver's normal, relative to its plane.
    const double mid = dot(r.n, box_centre(node.box) - r.x), spread = half_extent(node.box, r.n);
    if (mid + spread <= slack) return Visit::kSkip;  // all behind the receiver's plane
    // Is the receiver in front of every element of the node?
    const Vec3 to_x = r.x - node.centroid;
    const double distance = length(to_x);
    bool facing;
    if (node.face >= 0) {
      const scene::Face& f = scene.faces[std::size_t(node.face)];
      const double side = dot(f.normal, r.x - f.vertices[0]);
      if (side <= slack) return Visit::kSkip;  // behind the node's plane
      facing = true;
    } else {
      const ConeSide side = cone_side(node, to_x, distance, node.radius);
      if (side == ConeSide::kAway) return Visit::kSkip;
      facing = side == ConeSide::kToward;
    }
    if (node.child[0] < 0) return Visit::kNear;
    if (facing && mid - spread >= -slack && node.radius <= ratio(b) * distance) return Visit::kLink;
    return Visit::kOpen;
  }

  const scene::Scene& scene;
  const Hierarchy& h;
  const raytrace::RayScene& rays;
  double tolerance;
  const std::vector<float>* reach;  // per node, null: 1 everywhere
  double slack, margin;
};

// Contribution-weighted refinement (Hanrahan, Salzman and Aupperle 1991
// refine a link by its factor times its source's radiosity, "BF", not by
// its size alone). Before the operator is built the direct term is known at
// every collocation point, so each element's reflected radiosity can be
// estimated as
//     R^_e = max over channels of rho_e (max of H_direct over its points + H_amb),
// H_amb the ambient irradiance of the classic estimate (Cohen, Chen, Wallace
// and Greenberg 1988): the area mean of rho H_direct, times 1 / (1 - mean
// rho) for the bounces after it. A node's R^ is its elements' largest, and
// R_ref is the area mean of R^_e over the scene. A link's error grows as its
// factor F ~ (r/D)^2 times R^ times the first-order remainder (r/D)^2, so a
// node whose light is faint (R^_b < R_ref) keeps the error of a node of
// R_ref at ratio tolerance if it is linked at
//     r / D <= tolerance (R_ref / R^_b)^(1/4),
// widened at most kMaxReach times (a node as bright as R_ref or brighter is
// linked exactly as before). Its shadow rays follow its share of the light
// the same way: the strata of factor f become those of f min(1, R^/R_ref),
// and a near-field element whose weighted share is under one ray traces one.
// The estimate only steers where the work goes: every value stays the
// estimator it was (exact factors, unbiased visibility). The widening is
// detail::faint_node_reach, at most detail::kMaxReach.
struct ContributionScale {
  std::vector<float> reach;           // per node: factor >= 1 on the tolerance
  std::vector<float> node_weight;     // per node: min(1, R^_b / R_ref)
  std::vector<float> element_weight;  // per element: min(1, R^_e / R_ref)
};

// The weights above for the direct term H_direct at the collocation points
// (hierarchical_walk.cpp).
ContributionScale contribution_scale(const scene::Scene& s, const mesh::Mesh& mesh, const Hierarchy& h,
                                     const std::vector<Rgb>& direct);

// Builds the links and near entries of one receiver point: a row of the
// operator, or the gather at any other point (PointGather). Returns the
// rays it traced and the nodes it found hidden. A function of the point
// and `i` alone (its seeds are the row's and the pairs'), so a row built
// twice comes out the same.
class RowBuilder {
 public:
  RowBuilder(const scene::Scene& s, const mesh::Mesh& mesh, const Hierarchy& h,
             const raytrace::RayScene& rays, const TransportOptions& o);

  // The row of point i. With `group` (the walk of i's group), the group's
  // links first, then i's own walk from the group's start nodes.
  Walker::Counts build(int i, const Receiver& r, const Walker& walker, const ContributionScale* scale,
                       std::vector<Hierarchy::Link>& row_links,
                       std::vector<Hierarchy::Entry>& row_entries,
                       const GroupWalk* group = nullptr) const;

  // The walk of group g (number `index`, which seeds its rays), its points
  // g.rows of `receivers` (every row's; receiver_groups.cpp). With `from`
  // (the walk of a group that holds g's points): g's walk starts from what
  // that one left, and keeps its links.
  GroupWalk walk_group(const ReceiverGroup& g, int index, const std::vector<Receiver>& receivers,
                       const Walker& walker, const ContributionScale* scale,
                       const GroupWalk* from = nullptr) const;
  // The walk of outer group q of `groups`, or none when q holds a single
  // group (whose own walk is then the whole of it).
  std::optional<GroupWalk> walk_outer(const ReceiverGroups& groups, int q, const std::vector<Receiver>& receivers,
                                      const Walker& walker, const ContributionScale* scale) const;
  // The walk of group g of `groups` as the operator makes it: from its
  // outer group's walk.
  GroupWalk walk_in_outer(const ReceiverGroups& groups, int g, const std::vector<Receiver>& receivers,
                          const Walker& walker, const ContributionScale* scale) const;

 private:
  const scene::Scene& s;
  const mesh::Mesh& mesh;
  const Hierarchy& h;
  const raytrace::RayScene& rays;
  const TransportOptions& o;
  int fixed_strata;
  std::vector<std::uint8_t> maybe_occluded;

  // Node b's unoccluded factor from (x, n); a sample point on the node by
  // area (stratum q of m) and its element; a link of visible fraction v.
  double node_factor(const Vec3& x, const Vec3& n, const Hierarchy::Node& node) const;
  Vec3 sample_node(const Hierarchy::Node& node, int q, int m, Rng& rng, int& element) const;
  bool make_link(const Receiver& r, int b, double v, double f_est, Hierarchy::Link& link) const;
  // Element e's near-field values at point i, appended to `near` (per
  // unknown).
  void add_near(int i, const Receiver& r, int e, const ContributionScale* scale,
                std::vector<std::pair<std::uint32_t, double>>& near, std::uint64_t& rays_used) const;
};

// The outer groups that hold the groups (a wall, a floor): planar nodes of
// at most this many elements, whose walk their groups start from; they
// save CPU time on the generated offices (docs/tolerances.md, "Unknowns
// and transport").
constexpr int kOuterGroupElements = 256;

// The receiver groups of the collocation points (`point`, `face` per row;
// `row_element` an element of its face that each lies on, -1 for none: such
// a point belongs to no group and walks alone), at both levels: the first
// planar node of at most kGroupElements (inner) and kOuterGroupElements
// (outer) elements down every branch of the tree.
ReceiverGroups receiver_groups(const scene::Scene& s, const Hierarchy& h, const std::vector<Vec3>& point,
                               const std::vector<int>& face, const std::vector<int>& row_element);

}  // namespace penumbra::transport::detail
