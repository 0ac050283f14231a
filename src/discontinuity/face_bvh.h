// A bounding volume hierarchy over the faces' bounding boxes, for the two
// spatial queries of the critical-curve pass: the faces in front of an
// emitter (its candidate occluders) and the faces that may meet a wedge
// (a convex planar region). Both queries are conservative: they never miss a
// face that meets the region, and may return a few that do not.
#pragma once

#include <algorithm>
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

// A convex planar polygon (vertices in order, any orientation) with its
// unit normal, as a query region.
struct PlanarRegion {
  std::vector<Vec3> polygon;
  Vec3 normal;
};

class FaceBvh {
 public:
  explicit FaceBvh(const scene::Scene& scene);

  // Appends the faces whose bounds may meet `region` (the box straddles the
  // plane within `tolerance` and is not outside any of the region's edges).
  // `boxes_tested` (if given) is increased by the number of boxes tested.
  void query_region(const PlanarRegion& region, double tolerance, std::vector<int>& out,
                    std::uint64_t* boxes_tested = nullptr) const;

  // Appends the faces whose bounds reach beyond `tolerance` into the open
  // half-space dot(x - point, normal) > 0, less those below every node
  // that `reach(box, area)` refuses (the node's bounds and the largest area of its faces), which
  // are not looked at one by one: `reach` may refuse a node only where it
  // would refuse each of its faces given the face's own bounds and area.
  // Returns how many of the faces left out lie in front: those whose
  // bounds lie wholly beyond `tolerance`, and of the others those
  // `in_front(f)` accepts.
  template <class Reach, class InFront>
  std::uint64_t query_half_space(const Vec3& point, const Vec3& normal, double tolerance,
                                 Reach&& reach, InFront&& in_front, std::vector<int>& out) const {
    std::uint64_t beyond = 0;
    if (nodes.empty()) return beyond;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const int id = stack[--top];
      const Node& node = nodes[std::size_t(id)];
      double lo, hi;
      plane_range(node.bounds, point, normal, lo, hi);
      if (!(hi > tolerance)) continue;
      if (!reach(node.bounds, node.largest_area)) {
        beyond += count_in_front(id, point, normal, tolerance, in_front);
        continue;
      }
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i) {
          const int f = order[std::size_t(i)];
          plane_range(face_bounds[std::size_t(f)], point, normal, lo, hi);
          if (hi > tolerance) out.push_back(f);
        }
        continue;
      }
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
    return beyond;
  }

  // Calls visit(f) for every face but those of the nodes that `reach(box,
  // area)` refuses, as above; returns how many faces were left out.
  template <class Reach, class Visit>
  std::uint64_t for_each_within(Reach&& reach, Visit&& visit) const {
    std::uint64_t left_out = 0;
    if (nodes.empty()) return left_out;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes[std::size_t(stack[--top])];
      if (!reach(node.bounds, node.largest_area)) {
        left_out += std::uint64_t(node.faces);
        continue;
      }
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i) visit(order[std::size_t(i)]);
        continue;
      }
      stack[top++] = node.right;
      stack[top++] = node.left;
    }
    return left_out;
  }

  // Appends the faces whose bounds may meet the convex intersection of the
  // half-spaces dot(x - points[i], normals[i]) >= 0 (a box is left out only
  // when it lies wholly beyond `tolerance` outside one of them).
  void query_half_spaces(const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                         double tolerance, std::vector<int>& out) const;

  // Appends the faces whose bounds, grown by `tolerance`, the segment a-b
  // passes through (slab test).
  void query_segment(const Vec3& a, const Vec3& b, double tolerance, std::vector<int>& out) const;

  // The same faces, handed to `visit` in turn until it returns true (then
  // true, else false): a blocking test that stops at the first blocker.
  template <class Visit>
  bool any_on_segment(const Vec3& a, const Vec3& b, double tolerance, Visit&& visit) const {
    return find_face([&](const Bounds3& box) { return segment_meets(box, a, b, tolerance); }, visit);
  }

  // Calls visit(f) for the faces of every leaf whose box `keep(box)` accepts
  // (keep must accept every ancestor's box of a face it would accept; the
  // faces' own boxes are not tested), nearer children of x first; stops and
  // returns true as soon as visit does. `nodes_visited` (if given) is
  // increased by the nodes tested.
  template <typename Keep, typename Visit>
  bool search(const Vec3& x, Keep keep, Visit visit, std::uint64_t* nodes_visited) const {
    if (nodes.empty()) return false;
    // At most one entry per level and one more: the depth is below 40 for
    // any face count an int holds.
    int stack[160];
    int top = 0;
    stack[top++] = 0;
    std::uint64_t visited = 0;
    bool stopped = false;
    while (top > 0 && !stopped) {
      const Node& node = nodes[std::size_t(stack[--top])];
      ++visited;
      if (!keep(node.bounds)) continue;
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count && !stopped; ++i)
          stopped = visit(order[std::size_t(i)]);
        continue;
      }
      const double dl = distance_squared(nodes[std::size_t(node.left)].bounds, x);
      const double dr = distance_squared(nodes[std::size_t(node.right)].bounds, x);
      // Pushed last, popped first: the nearer child.
      if (dl <= dr) {
        stack[top++] = node.right;
        stack[top++] = node.left;
      } else {
        stack[top++] = node.left;
        stack[top++] = node.right;
      }
    }
    if (nodes_visited) *nodes_visited += visited;
    return stopped;
  }

  // Face f's own bounds, as the walks test them: inside every ancestor's
  // (their union), so a segment that meets them grown by a tolerance meets
  // every ancestor's too (segment_meets is monotone in the box), and
  // any_on_segment with that segment and tolerance visits f.
  const Bounds3& face_box(int f) const { return face_bounds[std::size_t(f)]; }

  // Does segment a-b pass through box `box` grown by `tolerance`? (Slab test.)
  static bool segment_meets(const Bounds3& box, const Vec3& a, const Vec3& b, double tolerance);

 private:

  // The walk every query is: the faces whose bounds, and whose nodes'
  // bounds, `may_hold(box)` accepts, handed to `visit` in the tree's order
  // until it returns true (then true, else false).
  template <class MayHold, class Visit>
  bool find_face(MayHold&& may_hold, Visit&& visit) const {
    if (nodes.empty()) return false;
    int stack[128];
    int top = 0;
    stack[top++] = 0;
    while (top > 0) {
      const Node& node = nodes[std::size_t(stack[--top])];
      if (!may_hold(node.bounds)) continue;
      if (node.left < 0) {
        for (int i = node.first; i < node.first + node.count; ++i) {
          const int f = order[std::size_t(i)];
          if (may_hold(face_bounds[std::size_t(f)]) && visit(f)) return true;
        }
        continue;
      }
      stack[top++] = node.left;
      stack[top++] = node.right;
    }
    return false;
  }

  struct Node {
    Bounds3 bounds;
    int left = -1, right = -1;  // children, or -1 for a leaf
    int first = 0, count = 0;   // leaf: faces order[first, first + count)
    int faces = 0;              // below it
    double largest_area = 0;    // of the faces below it
  };
  int build(int first, int count, const std::vector<Vec3>& centres,
            const std::vector<double>& areas);

  // The faces below node `id` in front of the half-space (query_half_space).
  template <class InFront>
  std::uint64_t count_in_front(int id, const Vec3& point, const Vec3& normal, double tolerance,
                               InFront& in_front) const {
    const Node& node = nodes[std::size_t(id)];
    double lo, hi;
    plane_range(node.bounds, point, normal, lo, hi);
    if (!(hi > tolerance)) return 0;
    if (lo > tolerance) return std::uint64_t(node.faces);
    if (node.left >= 0)
      return count_in_front(node.left, point, normal, tolerance, in_front) +
             count_in_front(node.right, point, normal, tolerance, in_front);
    std::uint64_t n = 0;
    for (int i = node.first; i < node.first + node.count; ++i) {
      const int f = order[std::size_t(i)];
      plane_range(face_bounds[std::size_t(f)], point, normal, lo, hi);
      if (lo > tolerance || (hi > tolerance && in_front(f))) ++n;
    }
    return n;
  }

  std::vector<Node> nodes;
  std::vector<int> order;
  std::vector<Bounds3> face_bounds;
};

}  // namespace penumbra::discontinuity
