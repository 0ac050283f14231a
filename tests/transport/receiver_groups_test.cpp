// Receiver groups of the hierarchical operator (transport/
// hierarchical_internal.h, receiver_groups.cpp) against what each of their
// points would decide alone, with oracles the groups do not use: the point
// level link criterion written out, many more shadow rays than the group
// traced, and every ray from every point to a node a face was said to hide.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "geometry/lambert.h"
#include "geometry/sampling.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/generate.h"
#include "scene/scene.h"
#include "support/cli.h"
#include "support/scenes.h"
#include "transport/hierarchical_internal.h"
#include "util/rng.h"

namespace penumbra::transport::detail {
namespace {

scene::Scene project_scene(const std::string& path) {
  return scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + path);
}

struct GroupedScene {
  GroupedScene(scene::Scene scene, double max_edge)
      : s(std::move(scene)),
        m(mesh::uniform_mesh(s, max_edge)),
        rays(s),
        h(build_hierarchy(s, m, nullptr, true)),
        walker(s, *h, rays, o.link_tolerance, nullptr),
        rows(s, m, *h, rays, o) {
    std::vector<int> face, row_element;
    for (std::size_t e = 0; e < m.elements.size(); ++e) {
      point.push_back(m.elements[e].centroid);
      face.push_back(m.elements[e].face);
      row_element.push_back(int(e));
      receivers.push_back({m.elements[e].centroid, s.faces[std::size_t(m.elements[e].face)].normal,
                           m.elements[e].face});
    }
    groups = receiver_groups(s, *h, point, face, row_element);
  }
  // Group gi's walk as the operator makes it: from its outer group's walk.
  GroupWalk walk(std::size_t gi) const { return rows.walk_in_outer(groups, int(gi), receivers, walker, nullptr); }
  // A point on node b's elements, by area.
  Vec3 sample(const Hierarchy::Node& node, Rng& rng, int& e) const {
    const double target = h->area_prefix[std::size_t(node.begin)] + rng.uniform() * node.area;
    int k = node.begin;
    while (k + 1 < node.end && h->area_prefix[std::size_t(k + 1)] <= target) ++k;
    e = h->order[std::size_t(k)];
    const mesh::Element& el = m.elements[std::size_t(e)];
    return square_to_triangle(rng.uniform(), rng.uniform(), m.vertices[std::size_t(el.v[0])].position,
                              m.vertices[std::size_t(el.v[1])].position,
                              m.vertices[std::size_t(el.v[2])].position);
  }
  TransportOptions o;
  scene::Scene s;
  mesh::Mesh m;
  raytrace::RayScene rays;
  std::shared_ptr<Hierarchy> h;
  Walker walker;
  RowBuilder rows;
  std::vector<Vec3> point;
  std::vector<Receiver> receivers;
  ReceiverGroups groups;
};

// Every point belongs to one group, on the group's face, inside its sphere
// and its rectangle's plane.
TEST(ReceiverGroups, PartitionThePointsByFace) {
  const GroupedScene t(project_scene("/scenes/cornell_box.json"), 0.1);
  std::vector<int> seen(t.point.size(), 0);
  for (const ReceiverGroup& g : t.groups.inner) {
    ASSERT_FALSE(g.rows.empty());
    EXPECT_LE(g.rows.size(), std::size_t(kGroupElements));  // constant elements: a point each
    const scene::Face& f = t.s.faces[std::size_t(g.face)];
    for (int i : g.rows) {
      ++seen[std::size_t(i)];
      EXPECT_EQ(t.receivers[std::size_t(i)].face, g.face);
      // 1e-12: rounding of the centre's frame coordinates at unit scale.
      EXPECT_LE(length(t.point[std::size_t(i)] - g.centre), g.radius + 1e-12);
    }
    for (const Vec3& c : g.corners) EXPECT_NEAR(f.frame.height(c), 0, 1e-12);
  }
  for (int k : seen) EXPECT_EQ(k, 1);
  // Every group lies in one outer group, on its face.
  for (std::size_t gi = 0; gi < t.groups.inner.size(); ++gi) {
    const ReceiverGroup& q = t.groups.outer[std::size_t(t.groups.outer_of[gi])];
    EXPECT_EQ(q.face, t.groups.inner[gi].face);
    for (int i : t.groups.inner[gi].rows) EXPECT_NE(std::find(q.rows.begin(), q.rows.end(), i), q.rows.end());
  }
}

// A node a group links for all its points must be one each point would
// link (wholly in front of it, facing it, radius at most the tolerance
// times the distance: the point walk's criterion written out here), and
// seen whole: the factor-weighted part of the group links that 64 rays per
// (point, link) find blocked is pinned. On a generated 300-face office at
// max-edge 1 m (every eighth group; the Cornell box at max-edge 0.1 links
// nothing by groups: a group's radius must be at most half the tolerance
// times the distance). Each group walks as the operator walks it, from
// its outer group's walk. Measured: 693 groups, 26,418 (point, link) pairs
// checked, 0.059% of their factor blocked (0.082% with groups of one
// level; 0.25% with half the group's rays, kGroupRays). Bound 0.15%: the
// one-level share with a margin of 1.8, under the 0.2% the operator may
// differ from the dense one.
// What the group links of every `stride`-th group of t come to, checked
// point by point: the point walk's link criterion (expectations), and the
// factor-weighted share that 64 rays per (point, link) find blocked.
struct LinkCheck {
  std::size_t pairs = 0;
  double linked = 0, blocked = 0;
};
LinkCheck check_group_links(const GroupedScene& t, std::size_t stride) {
  Rng rng(11);
  LinkCheck c;
  for (std::size_t gi = 0; gi < t.groups.inner.size(); gi += stride) {
    const ReceiverGroup& g = t.groups.inner[gi];
    const GroupWalk w = t.walk(gi);
    for (int b : w.links) {
      const Hierarchy::Node& node = t.h->nodes[std::size_t(b)];
      for (int i : g.rows) {
        const Receiver& r = t.receivers[std::size_t(i)];
        const double distance = length(node.centroid - r.x);
        EXPECT_LE(node.radius, t.o.link_tolerance * distance) << "node " << b << " point " << i;
        double f = 0;
        for (int k = node.begin; k < node.end; ++k) {
          const mesh::Element& el = t.m.elements[std::size_t(t.h->order[std::size_t(k)])];
          const scene::Face& face = t.s.faces[std::size_t(el.face)];
          EXPECT_GT(dot(face.normal, r.x - face.vertices[0]), 0)
              << "point " << i << " behind an element of node " << b;
          std::vector<Vec3> tri;
          for (int v : el.v) {
            const Vec3& p = t.m.vertices[std::size_t(v)].position;
            EXPECT_GE(dot(r.n, p - r.x), -1e-9 * t.s.diameter()) << "element behind the point's plane";
            tri.push_back(p);
          }
          f += point_polygon_form_factor(r.x, r.n, tri);
        }
        int hidden = 0;
        for (int q = 0; q < 64; ++q) {
          int e = 0;
          const Vec3 y = t.sample(node, rng, e);
          hidden += t.rays.occluded(r.x, y, r.face, t.m.elements[std::size_t(e)].face);
        }
        c.linked += f;
        c.blocked += f * hidden / 64.0;
        ++c.pairs;
      }
    }
  }
  return c;
}

TEST(ReceiverGroups, LinkOnlyWhatEveryPointWouldLinkAndSeesWhole) {
  const GroupedScene t(test::generated_office(300), 1.0);
  const LinkCheck c = check_group_links(t, 8);
  std::printf("%zu groups, %zu (point, group link) pairs, blocked share %.4f%% of the linked factor %.3f\n",
              t.groups.inner.size(), c.pairs, 100 * c.blocked / c.linked, c.linked);
  EXPECT_GT(c.pairs, 500u);  // the groups do link
  EXPECT_LE(c.blocked, 0.0015 * c.linked);
}

// A cluster whose elements all face a group's centre need not face every
// point of the group: two small faces (5 cm) meeting in a ridge 10 m above
// a floor, facing down and out at 89 degrees from the vertical, so that the
// far slope turns its back on floor points more than 0.17 m to the side.
// The cone test must widen the node's angular radius by the group's
// (Walker::classify_group): the group under the ridge (radius 0.31 m) is
// left to its points, which then skip the slope that faces away. Measured:
// 34 groups, 36 (point, group link) pairs (the slopes' own groups linking
// the floor), every one facing; with the group's radius left out of the
// cone test (a deliberate bug) the group under the ridge links it, and 12
// of its (point, element) pairs lie behind the far slope.
TEST(ReceiverGroups, AClusterIsLinkedOnlyWhereItFacesEveryPoint) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  test::add_face(s, {{-1.3, 0, -1}, {-1.3, 0, 1}, {2.7, 0, 1}, {2.7, 0, -1}}, grey);
  const double theta = 89 * kPi / 180, half = 0.025;
  for (const double side : {1.0, -1.0}) {
    // The slope through (side 0.03 - 0.01, 10, -0.29), over the centre of
    // a group (the floor's median splits put one at (-0.01, 0, -0.29)),
    // with normal (side sin, -cos, 0).
    const Vec3 c{side * 0.03 - 0.01, 10, -0.29}, t{std::cos(theta) * side, std::sin(theta), 0}, z{0, 0, 1};
    std::vector<Vec3> quad{c - t * half - z * half, c + t * half - z * half, c + t * half + z * half,
                           c - t * half + z * half};
    const Vec3 n = normalize(cross(quad[1] - quad[0], quad[2] - quad[1]));
    if (dot(n, Vec3{side * std::sin(theta), -std::cos(theta), 0}) < 0) std::reverse(quad.begin(), quad.end());
    test::add_face(s, quad, grey);
  }
  const GroupedScene t(std::move(s), 0.3);
  const LinkCheck c = check_group_links(t, 1);
  std::printf("%zu groups, %zu (point, group link) pairs\n", t.groups.inner.size(), c.pairs);
  EXPECT_GT(c.pairs, 0u);
}

// A node one face hides from a group's rectangle (hidden_from_group) is
// hidden from every point of it: every ray from each point to the node is
// blocked. Two rooms with a door (tests/data/scenes/two_rooms.json), every
// node of 8 or more elements against every group, the faces tried being
// each group's last hiders as in the walk. Measured: 2,012 (group, node)
// pairs found hidden at max-edge 0.4; a rectangle reduced to the group's
// centre (a deliberate bug) let rays through.
TEST(ReceiverGroups, NodesAFaceHidesFromTheGroupAreHiddenFromEveryPoint) {
  const GroupedScene t(project_scene("/tests/data/scenes/two_rooms.json"), 0.4);
  Rng rng(5);
  std::size_t hidden_pairs = 0, rays = 0, through = 0;
  for (const ReceiverGroup& g : t.groups.inner) {
    std::array<int, kOccluderCache> occluders;
    occluders.fill(-1);
    std::uint64_t used = 0;
    for (std::size_t b = 0; b < t.h->nodes.size(); ++b) {
      const Hierarchy::Node& node = t.h->nodes[b];
      if (node.end - node.begin < 8 || node.face == g.face) continue;
      if (!t.walker.hidden_from_group(g, node, occluders, used)) continue;
      ++hidden_pairs;
      for (int i : g.rows) {
        const Receiver& r = t.receivers[std::size_t(i)];
        for (int q = 0; q < 4; ++q) {
          int e = 0;
          const Vec3 y = t.sample(node, rng, e);
          ++rays;
          through += !t.rays.occluded(r.x, y, r.face, t.m.elements[std::size_t(e)].face);
        }
      }
    }
  }
  std::printf("%zu (group, node) pairs hidden, %zu rays, %zu through\n", hidden_pairs, rays, through);
  EXPECT_GT(hidden_pairs, 200u);
  EXPECT_EQ(through, 0u);
}

}  // namespace
}  // namespace penumbra::transport::detail
