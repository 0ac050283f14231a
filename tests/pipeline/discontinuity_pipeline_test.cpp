// End-to-end tests of the discontinuity pipeline of P. S. Heckbert,
// "Discontinuity Meshing for Radiosity", Third Eurographics Workshop on
// Rendering, 1992, section 2: critical curves (discontinuity::critical_segments,
// 2.1-2.2) -> discontinuity mesh (mesh::discontinuity_mesh, 2.3) -> solve
// (pipeline::run with RunOptions::mesh = "discontinuity", 2.4).
//
// The oracles are written here and produced by none of the code under test:
//  - mesh validity: element areas recomputed from the vertices against the
//    face's own area, and every critical segment sampled against the element
//    edges (DiscontinuityPipeline.MeshIsValid*, .RandomSmallScenes);
//  - the defining property of a discontinuity mesh: inside one element the
//    emitter is seen through the same occluder edges, with the same emitter
//    vertices visible (a back-projection and ray test written in this file,
//    .VisibilityIsHomogeneousInsideEachElement);
//  - the furnace, B = E / (1 - rho) (.FurnaceWithFloatingBlock);
//  - the uniform-mesh solution where both meshes estimate the same smooth
//    function (.CornellBoxAgreesWithUniformMeshOutsideShadows);
//  - the exact direct light by back-projection, integrated with a triangle
//    quadrature (.DirectLightL2ErrorBelowUniformMesh).
// Scenes that broke the mesher are kept as data with their stories
// (tests/data/discontinuity_pipeline/, .RegressionScenesFromData).
#include <gtest/gtest.h>
#include <unistd.h>  // write(), async-signal-safe

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <csignal>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "basis/basis.h"
#include "discontinuity/critical.h"
#include "geometry/lambert.h"
#include "geometry/polygon.h"
#include "mesh/mesh.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"
#include "util/rng.h"

namespace penumbra::pipeline {
namespace {

using discontinuity::CriticalSegment;
using scene::Face;
using scene::Scene;

Scene load(const std::string& relative) {
  return scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/" + relative);
}

int face_of_object(const Scene& s, const std::string& object) {
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.faces[f].object >= 0 && std::size_t(s.faces[f].object) < s.object_names.size() &&
        s.object_names[std::size_t(s.faces[f].object)] == object)
      return int(f);
  ADD_FAILURE() << "no face of object " << object;
  return -1;
}

std::array<Vec2, 3> local_corners(const mesh::Mesh& m, const mesh::Element& e) {
  return {m.vertices[std::size_t(e.v[0])].local, m.vertices[std::size_t(e.v[1])].local,
          m.vertices[std::size_t(e.v[2])].local};
}

// ---------------------------------------------------------------------------
// Mesh validity.

struct Validity {
  std::size_t elements = 0, segments = 0, samples = 0;
  double min_angle = 180;     // degrees, recomputed here from the vertex positions
  double worst_coverage = 0;  // largest sample distance to a curve edge / tolerance
  int problems = 0;           // checks failed
};

// Element edges of one face: end points in the face's frame and degree.
struct ElementEdge {
  Vec2 a, b;
  int degree;
};

// The checks every mesh must pass. Tolerances:
//  - areas, 1e-9 relative: the areas are recomputed here from the element
//    corners in the face's frame; with N < 1e5 elements their rounding sums
//    to about N * 1e-16 of the face, and where the mesher snapped a point
//    onto the boundary it bends by rounding only. A missing or doubled
//    element, or an overlap, changes the sum by a whole element (far more
//    than 1e-9 of the face, since no element is thinner than the mesher's
//    1e-9 snap tolerance).
//  - coverage, 1e-9 of the face diameter: the mesher snaps curves by at most
//    its snap tolerance (mesh::kSnapTolerance = 1e-9 of the face diameter)
//    and rounds Steiner points on them (1e-16), so a sample of a segment is
//    that close to an element edge on a curve of at most its degree. Samples
//    outside the face by more than that are clipped away, not covered.
//
// Every failure is reported as a test failure, unless `report` is false:
// then they are only counted in Validity::problems.
Validity expect_valid(const Scene& s, const std::vector<CriticalSegment>& segments,
                      const mesh::Mesh& m, const std::string& what, bool report = true) {
  Validity v;
  auto fail = [&](const std::string& message) {
    ++v.problems;
    if (report) ADD_FAILURE() << what << ": " << message;
  };
  v.elements = m.elements.size();
  v.segments = segments.size();
  if (m.face_elements.size() != s.faces.size()) {
    fail("element lists for " + std::to_string(m.face_elements.size()) + " faces, not " +
         std::to_string(s.faces.size()));
    return v;
  }
  std::vector<std::vector<ElementEdge>> edges(s.faces.size());
  for (std::size_t f = 0; f < s.faces.size(); ++f) {
    const Face& face = s.faces[f];
    double area = 0;
    for (int i : m.face_elements[f]) {
      const mesh::Element& e = m.elements[std::size_t(i)];
      if (e.face != int(f)) fail("element " + std::to_string(i) + " listed under another face");
      const auto p = local_corners(m, e);
      const double a = 0.5 * cross(p[1] - p[0], p[2] - p[0]);  // > 0: counter-clockwise
      if (!(a > 0)) {
        std::ostringstream text;
        text << "face " << f << " element " << i << " has area " << a;
        fail(text.str());
      }
      area += a;
      std::array<Vec3, 3> w;
      for (int k = 0; k < 3; ++k)
        w[std::size_t(k)] = m.vertices[std::size_t(e.v[std::size_t(k)])].position;
      for (int k = 0; k < 3; ++k) {
        const Vec3 e1 = w[std::size_t((k + 1) % 3)] - w[std::size_t(k)],
                   e2 = w[std::size_t((k + 2) % 3)] - w[std::size_t(k)];
        v.min_angle =
            std::min(v.min_angle, std::atan2(length(cross(e1, e2)), dot(e1, e2)) * 180 / kPi);
        if (e.edge_degree[std::size_t(k)] >= 0)
          edges[f].push_back(
              {p[std::size_t(k)], p[std::size_t((k + 1) % 3)], int(e.edge_degree[std::size_t(k)])});
      }
    }
    if (!(std::abs(area - face.area) <= 1e-9 * face.area)) {
      std::ostringstream text;
      text << "face " << f << " (" << face.source << "): elements cover " << area << " of "
           << face.area;
      fail(text.str());
    }
  }
  // The mesh's own minimum angle is the same number (its definition).
  if (!m.elements.empty() && !(std::abs(m.min_angle_degrees - v.min_angle) <= 1e-9)) {
    std::ostringstream text;
    text << "mesh reports minimum angle " << m.min_angle_degrees << ", elements have "
         << v.min_angle;
    fail(text.str());
  }

  constexpr int kSamples = 37;  // per segment, at the midpoints of 37 equal parts
  for (const CriticalSegment& c : segments) {
    if (c.face < 0 || std::size_t(c.face) >= s.faces.size()) {
      fail("segment on face " + std::to_string(c.face));
      continue;
    }
    const Face& face = s.faces[std::size_t(c.face)];
    const double tol = 1e-9 * polygon_diameter(face.vertices);
    std::vector<const ElementEdge*> near;
    for (const ElementEdge& e : edges[std::size_t(c.face)])
      if (std::max(e.a.x, e.b.x) >= std::min(c.a.x, c.b.x) - tol &&
          std::min(e.a.x, e.b.x) <= std::max(c.a.x, c.b.x) + tol &&
          std::max(e.a.y, e.b.y) >= std::min(c.a.y, c.b.y) - tol &&
          std::min(e.a.y, e.b.y) <= std::max(c.a.y, c.b.y) + tol)
        near.push_back(&e);
    // The sample farthest from the curve edges decides (one report per segment).
    double worst = 0;
    Vec2 worst_at;
    for (int i = 0; i < kSamples; ++i) {
      const Vec2 q = c.a + (c.b - c.a) * ((i + 0.5) / kSamples);
      if (!point_in_polygon(face.local, q) && distance_to_boundary(face.local, q) > tol) continue;
      ++v.samples;
      double best = INFINITY;
      for (const ElementEdge* e : near)
        if (e->degree <= c.degree) best = std::min(best, distance_to_segment(q, e->a, e->b));
      if (best > worst) worst = best, worst_at = q;
    }
    v.worst_coverage = std::max(v.worst_coverage, worst / tol);
    if (!(worst <= tol)) {
      std::ostringstream text;
      text.precision(17);
      text << "face " << c.face << " segment " << c.a << "-" << c.b << " (degree " << c.degree
           << ", occluder " << c.occluder << "): sample " << worst_at << " is " << worst
           << " from the nearest element edge on a curve of at most its degree, " << worst / tol
           << " times the tolerance " << tol;
      fail(text.str());
    }
  }
  return v;
}

// Critical curves, discontinuity mesh, checks; records the minimum angle.
Validity mesh_and_check(const Scene& s, const std::string& name, double max_edge = 0) {
  const auto segments = discontinuity::critical_segments(s, {});
  mesh::DiscontinuityMeshStats stats;
  const double h = max_edge > 0 ? max_edge : mesh::default_max_edge(s);
  const mesh::Mesh m = mesh::discontinuity_mesh(s, segments, h, &stats);
  const Validity v = expect_valid(s, segments, m, name);
  EXPECT_EQ(stats.segments, segments.size()) << name;
  EXPECT_EQ(stats.unsnapped_faces, 0u) << name;
  std::ostringstream angle;
  angle << v.min_angle;
  ::testing::Test::RecordProperty("min_angle_degrees_" + name, angle.str());
  std::cout << "[ pipeline ] " << name << ": " << v.segments << " segments, " << v.elements
            << " elements, " << v.samples << " segment samples checked, minimum angle "
            << v.min_angle << " degrees\n";
  return v;
}

// Degenerate scenes built in code. Materials: 0 white, 1 lamp.
Scene floor_and_lamp(double half = 0.15, double height = 2) {
  Scene s;
  test::add_material(s, "white", Rgb::all(0.5));
  test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -2, 2, -2, 2, 0, true, 0, 0);
  test::add_rect_z(s, -half, half, -half, half, height, false, 1, 1);
  return s;
}

// A closed box whose bottom lies on the floor, and a tilted triangle that
// touches the floor with one vertex: shadows start at the contact.
Scene occluder_touching_receiver() {
  Scene s = floor_and_lamp();
  test::add_box(s, {-0.6, -0.2, 0}, {-0.1, 0.25, 0.5}, false, 0, 2);
  test::add_face(s, {{0.3, 0.3, 0}, {0.8, 0.3, 0.4}, {0.5, 0.7, 0.5}}, 0, 3);
  return s;
}

// A vertical quad whose plane x = 0 cuts the lamp in two, and one whose plane
// y = -0.15 holds an edge of the lamp: wedges in the occluders' own planes.
Scene occluder_edge_on() {
  Scene s = floor_and_lamp();
  test::add_face(s, {{0, -0.3, 0.5}, {0, 0.3, 0.5}, {0, 0.3, 1}, {0, -0.3, 1}}, 0, 2);
  test::add_face(s, {{0.3, -0.15, 1}, {0.3, -0.15, 1.8}, {-0.3, -0.15, 1.8}, {-0.3, -0.15, 1}}, 0,
                 3);
  return s;
}

// Two overlapping quads of different objects in one plane, and a third that
// shares an edge with the first: equal depths, coincident wedges.
Scene coplanar_overlapping() {
  Scene s = floor_and_lamp();
  test::add_rect_z(s, -0.4, 0.1, -0.3, 0.2, 1, true, 0, 2);
  test::add_rect_z(s, -0.1, 0.35, -0.2, 0.3, 1, true, 0, 3);
  test::add_rect_z(s, 0.1, 0.3, -0.3, -0.1, 1, false, 0, 4);
  return s;
}

// A floor of three faces of one object meeting in a T-junction at the
// origin, under an occluder whose shadow covers the junction, and one whose
// edge (y = 0.075, z = 1) and the lamp's edge (y = 0.15, z = 2) span a plane
// through the floor's inner edge y = 0: shadow boundaries cross the shared
// edges and the T, and a penumbra ends on a shared edge.
Scene t_junctions() {
  Scene s;
  test::add_material(s, "white", Rgb::all(0.5));
  test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -2, 0, -2, 2, 0, true, 0, 0);
  test::add_rect_z(s, 0, 2, -2, 0, 0, true, 0, 0);
  test::add_rect_z(s, 0, 2, 0, 2, 0, true, 0, 0);
  test::add_rect_z(s, -0.15, 0.15, -0.15, 0.15, 2, false, 1, 1);
  test::add_rect_z(s, -0.3, 0.1, -0.35, 0.25, 1, true, 0, 2);
  test::add_rect_z(s, 0.2, 0.6, 0.075, 0.4, 1, true, 0, 3);
  return s;
}

// Occluders whose edges are collinear: two quads at z = 1 with edges on the
// line y = 0, and one at z = 0.5 whose edge y = -0.075 projects from the
// lamp vertices at y = 0.15 onto the same floor line y = -0.15 (rounded
// differently), overlapping one of theirs.
Scene collinear_segments() {
  Scene s = floor_and_lamp();
  test::add_rect_z(s, -0.6, -0.2, -0.4, 0, 1, true, 0, 2);
  test::add_rect_z(s, 0.1, 0.5, -0.4, 0, 1, true, 0, 3);
  test::add_rect_z(s, -0.15, 0.1, -0.075, 0.2, 0.5, true, 0, 4);
  return s;
}

// A corner (floor, and a wall x = 0 facing +x) under a lamp whose edge lies
// in the wall, with a quad between them.
Scene light_touching_wall() {
  Scene s;
  test::add_material(s, "white", Rgb::all(0.5));
  test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, 0, 2, -1, 1, 0, true, 0, 0);
  test::add_face(s, {{0, -1, 0}, {0, 1, 0}, {0, 1, 1.5}, {0, -1, 1.5}}, 0, 1);
  test::add_face(s, {{0, -0.1, 1}, {0, 0.1, 1}, {0.2, 0.1, 1}, {0.2, -0.1, 1}}, 1, 2);
  test::add_rect_z(s, 0.05, 0.4, -0.2, 0.2, 0.5, true, 0, 3);
  return s;
}

TEST(DiscontinuityPipeline, MeshIsValidOnTheExampleScenes) {
  for (const char* name : {"cornell_box.json", "paper_a_square_light.json",
                           "paper_b_distant_light.json", "paper_c_touching.json"}) {
    const Scene s = load(std::string("scenes/") + name);
    const Validity v = mesh_and_check(s, name);
    EXPECT_GT(v.segments, 0u) << name;
    EXPECT_GT(v.samples, 0u) << name;
  }
}

TEST(DiscontinuityPipeline, MeshIsValidOnDegenerateScenes) {
  const std::vector<std::pair<std::string, Scene>> scenes = {
      {"occluder_touching_receiver", occluder_touching_receiver()},
      {"occluder_edge_on", occluder_edge_on()},
      {"coplanar_overlapping", coplanar_overlapping()},
      {"t_junctions", t_junctions()},
      {"collinear_segments", collinear_segments()},
      {"light_touching_wall", light_touching_wall()}};
  for (const auto& [name, s] : scenes) {
    const Validity v = mesh_and_check(s, name);
    EXPECT_GT(v.segments, 0u) << name;
    EXPECT_GT(v.samples, 0u) << name;
  }
}

// ---------------------------------------------------------------------------
// Homogeneous visibility (Heckbert 1992, 2.1-2.3: the critical curves are
// where the topology of the visible part of the emitter changes, so between
// them, in every element of a discontinuity mesh, it is the same).

// The barycentric points of the test: every (a, b, c) in tenths with each
// coordinate in 0.1 .. 0.8, summing to 1: 36 points strictly inside.
std::vector<std::array<double, 3>> inner_barycentrics() {
  std::vector<std::array<double, 3>> out;
  for (int a = 1; a <= 8; ++a)
    for (int b = 1; a + b <= 9; ++b) out.push_back({a / 10.0, b / 10.0, (10 - a - b) / 10.0});
  return out;
}

// What a receiver point x sees of a convex polygonal emitter past convex
// occluder polygons, by back-projection (central projection from x onto the
// emitter's plane of each occluder's part between x and the emitter), as a
// sorted list of the features of the visible part of the emitter:
//  (0, f, k)  edge k (vertices k, k+1) of face f projects to a segment part
//             of which bounds the visible part: it lies inside the emitter
//             and inside no other face's projection;
//  (1, j, 0)  emitter edge j has a part that no projection covers;
//  (2, j, 0)  emitter vertex j is visible (inside no projection);
//  (3, f, k)  vertex k of face f projects inside the emitter and inside no
//             other face's projection (the VE events, which can leave the
//             other features unchanged: they make the oracle stricter).
// Between the VE and EV critical surfaces these stay the same; they change
// across every one of them (and at EEE events, which convex faces meeting at
// shared edges do not produce unless three of their edges are skew). Every
// face other than the receiver and the emitter occludes, from either side.
class ViewOracle {
 public:
  ViewOracle(const Scene& s, int emitter, int receiver) : scene(s), emitter(s.faces[std::size_t(emitter)]) {
    for (std::size_t f = 0; f < s.faces.size(); ++f) {
      if (int(f) == emitter || int(f) == receiver) continue;
      occluders.push_back(int(f));
      // Convex in its frame (the oracle's assumption), either orientation.
      const Face& face = s.faces[f];
      const std::size_t n = face.local.size();
      for (std::size_t k = 0; k < n; ++k)
        EXPECT_GT(cross(face.local[(k + 1) % n] - face.local[k], face.local[(k + 2) % n] - face.local[k]), 0)
            << "face " << f << " not convex";
    }
    // An edge or vertex shared by several faces (of one object: welded to
    // the bit) is named by its first face.
    for (int f : occluders) {
      const Face& face = s.faces[std::size_t(f)];
      for (std::size_t k = 0; k < face.vertices.size(); ++k) {
        const Vec3 &a = face.vertices[k], &b = face.vertices[(k + 1) % face.vertices.size()];
        first_edge.emplace(std::minmax(key(a), key(b)), Feature{0, f, int(k)});
        first_vertex.emplace(key(a), Feature{3, f, int(k)});
      }
    }
    delta = 1e-5 * std::sqrt(this->emitter.area);
    const std::size_t n = this->emitter.local.size();
    for (std::size_t k = 0; k < n; ++k)
      EXPECT_GT(cross(this->emitter.local[(k + 1) % n] - this->emitter.local[k],
                      this->emitter.local[(k + 2) % n] - this->emitter.local[k]),
                0);
    // What of the emitter lies in front of the receiver's plane (the same
    // for every point of the receiver): light from behind it does not reach
    // its front. Its edges keep their emitter edge (-1: the receiver's
    // horizon), its vertices their emitter vertex (-1: made by the clip).
    std::vector<Vec3> poly = this->emitter.vertices;
    lit_edge.resize(n);
    lit_vertex.resize(n);
    for (std::size_t k = 0; k < n; ++k) lit_edge[k] = lit_vertex[k] = int(k);
    const Face& r = s.faces[std::size_t(receiver)];
    receiver_frame = r.frame;
    receiver_margin = 1e-9 * s.diameter();
    clip(poly, lit_edge, lit_vertex, [&](const Vec3& p) { return r.frame.height(p); }, 0);
    for (const Vec3& p : poly) lit.push_back(this->emitter.frame.to_local(p));
  }

  using Feature = std::array<int, 3>;

  std::vector<Feature> signature(const Vec3& x) const {
    const double hx = emitter.frame.height(x);
    // At or behind the emitter's plane: nothing of it seen.
    if (!(hx > 0) || lit.size() < 3) return {{5, 0, 0}};
    // Each occluder's part strictly between the emitter's plane and x's
    // height, projected; every edge keeps the index of the face edge it is
    // part of (-1: made by the clipping), every vertex its face vertex (-1).
    struct Projected {
      int face;
      std::vector<Vec2> p;
      std::vector<int> edge, vertex;
    };
    std::vector<Projected> shadows;
    for (int f : occluders) {
      const Face& face = scene.faces[std::size_t(f)];
      std::vector<Vec3> poly = face.vertices;
      std::vector<int> edge(poly.size()), vertex(poly.size());
      for (std::size_t k = 0; k < poly.size(); ++k) edge[k] = vertex[k] = int(k);
      // Keep 0 < height < hx (1 - 1e-6): the rest cannot come between x
      // and the emitter, but for the part within 1e-6 hx of x's height,
      // which lands on the emitter only if it passes within 1e-6 of the
      // emitter's size of x (no sample point is that close to a face). At
      // x's own height it would project to infinity, and 1e-6 keeps the
      // projections within 1e6 emitter sizes, where the 2-D predicates
      // below still resolve the offsets `delta`.
      clip(poly, edge, vertex, [&](const Vec3& p) { return emitter.frame.height(p); }, 0);
      clip(poly, edge, vertex, [&](const Vec3& p) { return hx * (1 - 1e-6) - emitter.frame.height(p); }, 0);
      // And in front of the receiver's plane, by more than the loader's
      // weld tolerance (1e-9 of the scene): light reaching the receiver's
      // front passes nothing behind it, and an edge the receiver shares
      // with a neighbouring face projects onto the horizon itself, where
      // rounding alone would decide whether it bounds the visible part.
      clip(poly, edge, vertex, [&](const Vec3& p) { return receiver_frame.height(p); }, receiver_margin);
      if (poly.size() < 3) continue;
      Projected pr{f, {}, edge, vertex};
      for (const Vec3& p : poly) {
        const double hp = emitter.frame.height(p);
        pr.p.push_back(emitter.frame.to_local(x + (p - x) * (hx / (hx - hp))));
      }
      if (signed_area(pr.p) < 0) {  // counter-clockwise; edge k runs p[k] -> p[k+1]
        std::reverse(pr.p.begin(), pr.p.end());
        std::reverse(pr.vertex.begin(), pr.vertex.end());
        std::vector<int> e(pr.edge.size());
        for (std::size_t k = 0; k < e.size(); ++k) e[k] = pr.edge[(2 * e.size() - 2 - k) % e.size()];
        pr.edge = e;
      }
      shadows.push_back(std::move(pr));
    }
    std::vector<Feature> out;
    const std::vector<Vec2>& em = lit;
    // Has segment a-b a part inside the emitter that no projection covers?
    auto uncovered = [&](const Vec2& a, const Vec2& b) {
      double lo = 0, hi = 1;
      if (!inside_interval(em, a, b, lo, hi)) return false;
      std::vector<std::pair<double, double>> covered;
      for (const Projected& pr : shadows) {
        double l = lo, h = hi;
        if (inside_interval(pr.p, a, b, l, h)) covered.push_back({l, h});
      }
      std::sort(covered.begin(), covered.end());
      double at = lo;
      const double gap = 1e-9 * (hi - lo);
      for (const auto& [l, h] : covered) {
        if (l > at + gap) return true;
        at = std::max(at, h);
      }
      return hi > at + gap;
    };
    // A projected edge bounds the visible part where the side just outside
    // its face is visible (an edge between two faces of one object that
    // both project to the same side is inside their union: no feature); a
    // projected vertex is a corner of it if some point next to it is.
    for (const Projected& pr : shadows) {
      const std::size_t n = pr.p.size();
      for (std::size_t k = 0; k < n; ++k) {
        const Vec2 a = pr.p[k], b = pr.p[(k + 1) % n], d = b - a;
        const double len = std::sqrt(dot(d, d));
        if (pr.edge[k] >= 0 && len > 0) {
          const Vec2 out_side = Vec2{d.y, -d.x} * (delta / len);  // right of a CCW edge
          if (uncovered(a + out_side, b + out_side)) out.push_back(edge_name(pr.face, pr.edge[k]));
        }
        if (pr.vertex[k] >= 0 && strictly_inside(em, a)) {
          bool corner = false;
          for (int j = 0; j < 8 && !corner; ++j) {
            const Vec2 q = a + Vec2{std::cos(j * kPi / 4), std::sin(j * kPi / 4)} * delta;
            corner = uncovered(q, q);
          }
          if (corner) out.push_back(vertex_name(pr.face, pr.vertex[k]));
        }
      }
    }
    const Vec2 centre = centroid(em);
    for (std::size_t j = 0; j < em.size(); ++j) {
      const Vec2 a = em[j], b = em[(j + 1) % em.size()], d = b - a;
      const Vec2 in_side = Vec2{-d.y, d.x} * (delta / std::sqrt(dot(d, d)));
      if (uncovered(a + in_side, b + in_side)) out.push_back({lit_edge[j] >= 0 ? 1 : 4, std::max(0, lit_edge[j]), 0});
      const Vec2 towards = centre - a;
      const Vec2 q = a + towards * (delta / std::sqrt(dot(towards, towards)));
      if (lit_vertex[j] >= 0 && uncovered(q, q)) out.push_back({2, lit_vertex[j], 0});
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

 private:
  using Key = std::array<double, 3>;
  static Key key(const Vec3& p) { return {p.x, p.y, p.z}; }
  Feature edge_name(int f, int k) const {
    const Face& face = scene.faces[std::size_t(f)];
    const Vec3 &a = face.vertices[std::size_t(k)], &b = face.vertices[(std::size_t(k) + 1) % face.vertices.size()];
    return first_edge.at(std::minmax(key(a), key(b)));
  }
  Feature vertex_name(int f, int k) const {
    return first_vertex.at(key(scene.faces[std::size_t(f)].vertices[std::size_t(k)]));
  }
  static Vec2 centroid(const std::vector<Vec2>& p) {
    Vec2 c{0, 0};
    for (const Vec2& q : p) c = c + q;
    return c * (1.0 / double(p.size()));
  }

  // Sutherland-Hodgman clip to value(p) > at, keeping edge and vertex labels.
  template <class Value>
  static void clip(std::vector<Vec3>& poly, std::vector<int>& edge, std::vector<int>& vertex,
                   const Value& value, double at) {
    std::vector<Vec3> p;
    std::vector<int> e, v;
    const std::size_t n = poly.size();
    for (std::size_t k = 0; k < n; ++k) {
      const Vec3 &a = poly[k], &b = poly[(k + 1) % n];
      const double da = value(a) - at, db = value(b) - at;
      if (da > 0) {  // a stays, and the part of edge k after it
        p.push_back(a);
        v.push_back(vertex[k]);
        e.push_back(edge[k]);
      }
      if ((da > 0) != (db > 0)) {  // a crossing: leaving starts the clip edge
        p.push_back(a + (b - a) * (da / (da - db)));
        v.push_back(-1);
        e.push_back(da > 0 ? -1 : edge[k]);
      }
    }
    poly = p;
    edge = e;
    vertex = v;
  }

  static bool strictly_inside(const std::vector<Vec2>& poly, const Vec2& q) {
    for (std::size_t k = 0; k < poly.size(); ++k)
      if (cross(poly[(k + 1) % poly.size()] - poly[k], q - poly[k]) <= 0) return false;
    return true;
  }

  // Narrows [lo, hi] to the parameters of a + t (b - a) strictly inside the
  // convex, counter-clockwise polygon (Cyrus-Beck); false if none. A point
  // (a == b) is inside or not.
  static bool inside_interval(const std::vector<Vec2>& poly, const Vec2& a, const Vec2& b, double& lo,
                              double& hi) {
    for (std::size_t k = 0; k < poly.size(); ++k) {
      const Vec2 d = poly[(k + 1) % poly.size()] - poly[k];
      const double fa = cross(d, a - poly[k]), fb = cross(d, b - poly[k]);  // > 0: inner side
      if (fa <= 0 && fb <= 0) return false;
      if (fa < 0) lo = std::max(lo, fa / (fa - fb));
      if (fb < 0) hi = std::min(hi, fa / (fa - fb));
    }
    return lo < hi || (a.x == b.x && a.y == b.y);
  }

  const Scene& scene;
  const Face& emitter;
  Frame receiver_frame;
  double receiver_margin = 0;
  std::vector<Vec2> lit;                // the emitter in front of the receiver, its frame
  std::vector<int> lit_edge, lit_vertex;  // their emitter edge and vertex, or -1
  std::vector<int> occluders;
  std::map<std::pair<Key, Key>, Feature> first_edge;
  std::map<Key, Feature> first_vertex;
  // Offset to either side of a feature: 1e-5 of the emitter's size (far
  // above rounding at 1e6 emitter sizes, far below any sample's distance to
  // an event).
  double delta = 0;
};

struct Homogeneity {
  int elements = 0;  // elements checked
  int mixed = 0;     // of them, where the samples disagree
  // Of the mixed, those whose views differ in one edge only, visible or not
  // with every vertex unchanged: an edge piece shrinking to nothing between
  // two others that cross it, an EEE event (three edges in general
  // position), which the critical set does not have. An EV or VE event
  // changes a vertex (an emitter vertex covered, an occluder vertex
  // crossing the emitter's edge); a face plane swaps two edges of one face.
  int eee = 0;
  std::set<std::vector<ViewOracle::Feature>> seen;
  std::string first_mixed;  // what the first mixed elements' samples disagree on
};

std::string describe(const std::vector<ViewOracle::Feature>& features) {
  static const char* kind[] = {"edge", "emitter edge", "emitter vertex", "vertex", "horizon", "behind"};
  std::ostringstream out;
  for (const auto& f : features) {
    out << " " << kind[f[0]] << " ";
    if (f[0] == 0 || f[0] == 3) out << f[2] << " of face ";
    out << f[1] << ";";
  }
  return out.str();
}

// The footprints on face `receiver` of the objects standing on its plane:
// the convex hull of each object's vertices in the plane, in the face frame
// (the elements under a box standing on the floor are in the dark; the
// oracle, seeing faces edge-on from there, is not asked about them).
std::vector<std::vector<Vec2>> footprints(const Scene& s, int receiver) {
  const Face& r = s.faces[std::size_t(receiver)];
  std::map<int, std::vector<Vec2>> on_plane;
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.faces[f].object != r.object)
      for (const Vec3& p : s.faces[f].vertices)
        if (std::abs(r.frame.height(p)) < 1e-9 * s.diameter())
          on_plane[s.faces[f].object].push_back(r.frame.to_local(p));
  std::vector<std::vector<Vec2>> out;
  for (auto& [object, points] : on_plane) {
    // Andrew's monotone chain.
    std::sort(points.begin(), points.end(), [](const Vec2& a, const Vec2& b) {
      return a.x < b.x || (a.x == b.x && a.y < b.y);
    });
    points.erase(std::unique(points.begin(), points.end(),
                             [](const Vec2& a, const Vec2& b) { return a.x == b.x && a.y == b.y; }),
                 points.end());
    if (points.size() < 3) continue;
    std::vector<Vec2> hull(2 * points.size());
    std::size_t k = 0;
    for (int pass = 0; pass < 2; ++pass) {
      const std::size_t start = k;
      for (std::size_t i = 0; i < points.size(); ++i) {
        const Vec2& p = pass == 0 ? points[i] : points[points.size() - 1 - i];
        while (k >= start + 2 && cross(hull[k - 1] - hull[k - 2], p - hull[k - 2]) <= 0) --k;
        hull[k++] = p;
      }
      --k;
    }
    hull.resize(k);
    if (hull.size() >= 3) out.push_back(hull);
  }
  return out;
}

Homogeneity check_homogeneity(const mesh::Mesh& m, int face, const ViewOracle& oracle,
                              const std::vector<std::vector<Vec2>>& skip = {}) {
  Homogeneity h;
  const auto bary = inner_barycentrics();
  for (int i : m.face_elements[std::size_t(face)]) {
    const mesh::Element& e = m.elements[std::size_t(i)];
    const Vec3 p0 = m.vertices[std::size_t(e.v[0])].position,
               p1 = m.vertices[std::size_t(e.v[1])].position,
               p2 = m.vertices[std::size_t(e.v[2])].position;
    const Vec2 c = (m.vertices[std::size_t(e.v[0])].local + m.vertices[std::size_t(e.v[1])].local +
                    m.vertices[std::size_t(e.v[2])].local) *
                   (1.0 / 3);
    if (std::any_of(skip.begin(), skip.end(),
                    [&](const std::vector<Vec2>& hull) { return point_in_polygon(hull, c); }))
      continue;
    std::map<std::vector<ViewOracle::Feature>, Vec3> here;
    for (const auto& b : bary) {
      const Vec3 x = p0 * b[0] + p1 * b[1] + p2 * b[2];
      const auto sig = oracle.signature(x);
      here.emplace(sig, x);
      h.seen.insert(sig);
    }
    ++h.elements;
    if (here.size() > 1) {
      // The features not shared by all the element's views.
      std::map<ViewOracle::Feature, int> count;
      for (const auto& [sig, x] : here)
        for (const auto& f : sig) ++count[f];
      std::set<ViewOracle::Feature> differing;
      for (const auto& [f, c] : count)
        if (c < int(here.size())) differing.insert(f);
      if (differing.size() == 1 && (*differing.begin())[0] <= 1) {
        ++h.eee;
        continue;
      }
      if (h.mixed++ >= 12) continue;
      std::ostringstream out;
      out << "\nelement " << i << " (" << p0 << ", " << p1 << ", " << p2 << "): " << here.size()
          << " views, differing in";
      for (const auto& [sig, x] : here) {
        std::vector<ViewOracle::Feature> own;
        for (const auto& f : sig)
          if (count[f] < int(here.size())) own.push_back(f);
        out << "\n  at " << x << ":" << describe(own);
      }
      h.first_mixed += out.str();
    }
  }
  return h;
}

TEST(DiscontinuityPipeline, VisibilityIsHomogeneousInsideEachElement) {
  const Scene s = load("scenes/paper_a_square_light.json");
  const int floor = face_of_object(s, "floor"), occluder = face_of_object(s, "occluder"),
            lamp = face_of_object(s, "lamp");
  ASSERT_GE(std::min({floor, occluder, lamp}), 0);
  ASSERT_EQ(s.faces.size(), 3u);
  const ViewOracle oracle(s, lamp, floor);
  // Coarse: elements 1 m across on the 4 m floor, so that the uniform mesh's
  // elements are much larger than the penumbrae and must straddle them.
  const double max_edge = 1.0;
  const auto segments = discontinuity::critical_segments(s, {});
  const mesh::Mesh dm = mesh::discontinuity_mesh(s, segments, max_edge);
  const Homogeneity d = check_homogeneity(dm, floor, oracle);
  const mesh::Mesh um = mesh::uniform_mesh(s, max_edge);
  const Homogeneity u = check_homogeneity(um, floor, oracle);
  std::cout << "[ pipeline ] homogeneous visibility, scene (a), max_edge " << max_edge << ": "
            << d.elements << " discontinuity-mesh floor elements checked, " << d.mixed << " mixed, "
            << d.seen.size() << " distinct visibility classes; uniform mesh: " << u.mixed << " of "
            << u.elements << " elements mixed\n";
  RecordProperty("discontinuity_floor_elements_checked", d.elements);
  RecordProperty("uniform_floor_elements_mixed", u.mixed);
  EXPECT_EQ(d.mixed, 0) << "elements of the discontinuity mesh whose samples see the emitter "
                           "clipped by different occluder edges or vertices; "
                        << d.first_mixed;
  // Not vacuous: the floor shows the umbra, the fully lit part and the
  // penumbra's regions (each edge, vertex and emitter corner event).
  EXPECT_GE(d.seen.size(), 10u);
  // The same check must be able to fail: on the uniform mesh, elements
  // straddle the shadow's boundaries.
  EXPECT_GT(u.mixed, 0);
}

// The same property on the shipped Cornell box, where two blocks (ten
// occluding faces, vertical edges standing on the floor) shadow the floor:
// the mesh `solve --mesh discontinuity` builds for linear elements (with its
// layers), every floor element, and every element of the blocks' tops.
TEST(DiscontinuityPipeline, VisibilityIsHomogeneousInsideEachElementOnTheCornellBox) {
  const Scene s = load("scenes/cornell_box.json");
  const int floor = face_of_object(s, "floor"), lamp = face_of_object(s, "light");
  ASSERT_GE(std::min(floor, lamp), 0);
  const auto segments = discontinuity::critical_segments(s, {});
  const mesh::Mesh m = lit_discontinuity_mesh(s, segments, mesh::default_max_edge(s));
  const auto under_blocks = footprints(s, floor);
  ASSERT_EQ(under_blocks.size(), 2u);
  const Homogeneity d = check_homogeneity(m, floor, ViewOracle(s, lamp, floor), under_blocks);
  std::cout << "[ pipeline ] homogeneous visibility, Cornell box floor: " << d.elements
            << " elements checked, " << d.mixed << " mixed, " << d.eee
            << " mixed by an EEE event only, " << d.seen.size() << " distinct views\n";
  EXPECT_EQ(d.mixed, 0) << d.first_mixed;
  EXPECT_GE(d.seen.size(), 20u);
  // Measured: 0. Before the EEE curves (discontinuity/eee.h), 8 elements
  // of about a millimetre beside the short block's back foot, where the
  // lamp's right edge, the tall block's left vertical edge and the short
  // block's top back edge, three skew edges, meet in projection; the mesh
  // now has that EEE curve. (With the curve but without the fan rings along
  // it, fan_grids.cpp, 1: a sliver 23 um thin along one of its chords in
  // the angle it makes with the footprint, some of whose samples lay
  // between the chord and the conic, the bound being 9.6 um here.)
  EXPECT_EQ(d.eee, 0);
}

// One view per cell, on every face of every shipped scene (scenes/: the
// Cornell box and the paper's three), for both meshes solve makes: the one
// for quadratic elements (the default; no light, no layers) and the lit one
// for linear elements (layers). For each element, 36 points strictly inside
// (barycentric coordinates 0.1 to 0.8) are classified by the
// back-projection oracle above, for every emitter of the scene against
// every other face; the element must show one view. Tolerance band: the
// samples stay a tenth of the element's altitudes away from its edges, far
// more than the 1e-9 of the face within which the mesher keeps every
// critical curve on element edges (mesh.h) and than the oracle's own probes
// (1e-5 of the emitter's size), so no sample lies where rounding could put
// it on the wrong side of a curve that is there. EEE events (three skew
// edges: no critical curve of ours) are counted apart, as in the floor
// test, and pinned at what was measured. The parts of a face under a
// footprint (inside a block standing on it) are left out, as on the floor
// above.
// The deliberate bug tried: the EV wedges of emitter vertex 0 left out
// (enumerate_polygon_emitter); the Cornell floor then shows mixed elements
// and this test fails (docs/testing.md).
TEST(DiscontinuityPipeline, OneViewPerCellOnEveryFaceOfTheShippedScenes) {
  int eee = 0, elements = 0;
  for (const char* name : {"scenes/cornell_box.json", "scenes/paper_a_square_light.json",
                           "scenes/paper_b_distant_light.json", "scenes/paper_c_touching.json"}) {
    const Scene s = load(name);
    const auto segments = discontinuity::critical_segments(s, {});
    for (const bool lit : {false, true}) {
      const mesh::Mesh m = lit_discontinuity_mesh(s, segments, mesh::default_max_edge(s), nullptr, lit);
      for (std::size_t e = 0; e < s.faces.size(); ++e) {
        if (!s.material_of(int(e)).emits()) continue;
        for (std::size_t f = 0; f < s.faces.size(); ++f) {
          if (f == e) continue;
          const Homogeneity h =
              check_homogeneity(m, int(f), ViewOracle(s, int(e), int(f)), footprints(s, int(f)));
          elements += h.elements;
          eee += h.eee;
          EXPECT_EQ(h.mixed, 0) << name << (lit ? ", lit mesh" : ", mesh for quadratic elements")
                                << ", face " << f << " ("
                                << s.object_names[std::size_t(s.faces[f].object)] << ")"
                                << h.first_mixed;
        }
      }
    }
  }
  std::cout << "[ pipeline ] one view per cell, shipped scenes: " << elements
            << " elements checked, " << eee << " mixed by an EEE event only\n";
  EXPECT_GT(elements, 10000);
  // Measured: 10 (19 before the EEE curves, discontinuity/eee.h). The
  // Cornell floor, 0 and 0 (was 3 and 6: the EEE curve of the floor test
  // above). The short block's face towards the tall one, 5 and 5
  // (unchanged): no EEE event, though the oracle's rule (one edge differs,
  // no vertex) counts them as one. That face's plane cuts the
  // lamp, so what its points see is the lamp clipped by the plane (the
  // horizon); the lamp edge that vanishes there does so at its corner with
  // the horizon, a vertex the clip makes (the oracle names no vertex for
  // it), as the tall block's edge passes over it: an EV event of that
  // clipped corner, which the critical set does not have yet.
  EXPECT_LE(eee, 10);
}

// EEE events (discontinuity/eee.h) on two skew strips under a square lamp
// (tests/data/discontinuity/eee_skew_bars.json): with their polylines in
// the mesh, every floor element shows one view, as the back-projection
// oracle above classifies its 36 inner points, for both meshes solve makes;
// without them (CriticalOptions::eee off, the mesher as it was before) the
// floor has elements that two views share along an EEE curve, so the check
// can fail. The deliberate bug tried: every third EEE segment dropped (eee.cpp);
// elements then straddle the curves where the pieces are missing and the
// check fails.
TEST(DiscontinuityPipeline, OneViewPerCellAcrossEeeCurves) {
  const Scene s = load("tests/data/discontinuity/eee_skew_bars.json");
  const int floor = face_of_object(s, "floor"), lamp = face_of_object(s, "lamp");
  ASSERT_GE(std::min(floor, lamp), 0);
  const ViewOracle oracle(s, lamp, floor);
  discontinuity::CriticalOptions off;
  off.eee = false;
  const auto with = discontinuity::critical_segments(s, {}), without = discontinuity::critical_segments(s, off);
  for (const bool lit : {false, true}) {
    const mesh::Mesh m = lit_discontinuity_mesh(s, with, mesh::default_max_edge(s), nullptr, lit);
    const Homogeneity d = check_homogeneity(m, floor, oracle);
    const mesh::Mesh m0 = lit_discontinuity_mesh(s, without, mesh::default_max_edge(s), nullptr, lit);
    const Homogeneity d0 = check_homogeneity(m0, floor, oracle);
    std::cout << "[ pipeline ] skew strips, " << (lit ? "lit mesh" : "mesh for quadratic elements")
              << ": with EEE curves " << d.elements << " elements, " << d.mixed << " mixed, " << d.eee
              << " mixed by an EEE event; without them " << d0.elements << " elements, " << d0.mixed
              << " mixed, " << d0.eee << " mixed by an EEE event\n";
    EXPECT_EQ(d.mixed, 0) << d.first_mixed;
    EXPECT_EQ(d.eee, 0);
    // Without them: elements whose views differ by one edge (d0.eee, the
    // oracle's EEE signature) and a few where two EEE curves cross inside
    // one element (two edges differ: counted as mixed).
    EXPECT_GT(d0.eee, 0);
    EXPECT_GE(d.seen.size(), 20u);
  }
}

// Across an EEE curve the exact direct light (back-projection, none of the
// critical-curve code) is C1 but its second derivative jumps, as across the
// planar degree-2 events: the visible part of the lamp gains or loses a
// triangle whose sides both grow with the distance from the curve, an area
// quadratic in it. Measured on the floor of the skew strips, across a
// polyline vertex (an exact curve point) 3 cm from every other curve:
// second differences of the form factor on either side, h = 0.5 mm apart,
// at 2h .. 4h from the curve, against the same statistic across a point
// 1 cm off the curve (its stencil 8 mm from it and 2 cm from the others),
// where the light is smooth and the two sides differ only by the third
// derivative times 6h. Tolerance: the jump must be five times the smooth
// point's difference, and above the rounding of the form factors (1e-13
// over h^2 = 2.5e-7: 4e-7) by four orders.
TEST(DiscontinuityPipeline, SecondDerivativeOfTheLightJumpsAcrossAnEeeCurve) {
  const Scene s = load("tests/data/discontinuity/eee_skew_bars.json");
  const int floor = face_of_object(s, "floor"), lamp = face_of_object(s, "lamp");
  ASSERT_GE(std::min(floor, lamp), 0);
  const auto segs = discontinuity::critical_segments(s, {});
  const transport::ExactDirect exact(s);
  const Face& f = s.faces[std::size_t(floor)];
  const double h = 5e-4;
  auto ff = [&](const Vec3& x) { return exact.visible_form_factor(x, f.normal, floor, lamp); };
  // (second difference left, right) across x along n, at 2h..4h either side.
  auto sides = [&](const Vec3& x, const Vec3& n) {
    auto at = [&](double k) { return ff(x + n * (k * h)); };
    const double left = (at(-4) - 2 * at(-3) + at(-2)) / (h * h);
    const double right = (at(2) - 2 * at(3) + at(4)) / (h * h);
    return std::pair{left, right};
  };
  int checked = 0;
  for (std::size_t i = 1; i < segs.size() && checked < 4; ++i) {
    const CriticalSegment &c = segs[i], &prev = segs[i - 1];
    if (c.kind != discontinuity::CurveKind::kEEE || prev.curve != c.curve) continue;
    // A vertex joining two pieces, farther than 3 cm from every other curve.
    const Vec2 q = c.a;
    bool clear = true;
    for (const CriticalSegment& o : segs)
      if (o.face == floor && o.curve != c.curve && distance_to_segment(q, o.a, o.b) < 0.03) clear = false;
    if (!clear) continue;
    const Vec3 x = f.frame.to_world(q);
    const Vec3 n = normalize(cross(f.normal, f.frame.to_world(c.b) - f.frame.to_world(prev.a)));
    const auto [l, r] = sides(x, n);
    const auto [l0, r0] = sides(x + n * 0.01, n);
    std::cout << "[ pipeline ] EEE curve " << c.curve << " at " << x << ": second difference " << l << " | " << r
              << " (jump " << std::abs(l - r) << "); 1 cm off: " << l0 << " | " << r0 << "\n";
    EXPECT_GT(std::abs(l - r), 5 * std::abs(l0 - r0));
    EXPECT_GT(std::abs(l - r), 4e-3);
    ++checked;
  }
  EXPECT_EQ(checked, 4);
}

// The exact direct B (green) at points of face `face`, by back-projection.
std::vector<double> exact_direct_green(const Scene& s, int face, const std::vector<Vec3>& points) {
  const transport::ExactDirect exact(s);
  const Face& f = s.faces[std::size_t(face)];
  std::vector<double> truth;
  for (const Vec3& p : points)
    truth.push_back(s.material_of(face).reflectance[1] * exact.irradiance(p, f.normal, face)[1]);
  return truth;
}

// The stored B (green) of the direct-only discontinuity-mesh solution with
// elements `kind` at points of face `face`, and its element count.
std::pair<std::vector<double>, std::size_t> stored_direct_green(const Scene& s, int face, basis::Kind kind,
                                                                const std::vector<Vec3>& points) {
  RunOptions o;
  o.basis = kind;
  o.mesh = "discontinuity";
  o.transport.direct_only = true;
  const Solution sol = run(s, o);
  const basis::Locator locator(sol.mesh, s.faces.size());
  const Face& f = s.faces[std::size_t(face)];
  std::vector<double> b;
  for (const Vec3& p : points)
    b.push_back(basis::evaluate(kind, sol.dofs, {}, sol.radiosity, locator.locate(face, f.frame.to_local(p)))[1]);
  return {b, sol.mesh.elements.size()};
}

// The stored solution next to the blocks' feet on the Cornell box, direct
// light only, against the exact back-projection (produced by none of the
// mesh, basis or solve code): rings of points 3, 6 and 12 mm around every
// corner of both footprints (outside them), and the two floor points where
// the solution was once far off (43 times too bright 6 mm behind the tall
// block's back corner: one DOF shared by the fan of elements at the corner;
// 24% too dark in front of its right corner: a face plane's curve
// missing). Errors relative to the floor's brightest exact value.
TEST(DiscontinuityPipeline, CornellBoxDirectLightAtTheBlocksFeet) {
  const Scene s = load("scenes/cornell_box.json");
  const int floor = face_of_object(s, "floor");
  const Face& f = s.faces[std::size_t(floor)];
  std::vector<Vec3> points = {{0.31786, 0, 0.46134}, {0.45606, 0, 0.23766}};
  for (const auto& hull : footprints(s, floor))
    for (const Vec2& c : hull)
      for (double r : {0.003, 0.006, 0.012})
        for (int k = 0; k < 24; ++k) {
          const Vec2 q = c + Vec2{std::cos(k * kPi / 12), std::sin(k * kPi / 12)} * r;
          if (!point_in_polygon(hull, q)) points.push_back(f.frame.to_world(q));
        }
  ASSERT_GT(points.size(), 300u);
  const std::vector<double> truth = exact_direct_green(s, floor, points);
  const double brightest = *std::max_element(truth.begin(), truth.end());
  for (const basis::Kind kind : {basis::Kind::kLinear, basis::Kind::kQuadratic}) {
    const std::vector<double> stored = stored_direct_green(s, floor, kind, points).first;
    double sum2 = 0, worst = 0, reported[2] = {0, 0}, own[2] = {0, 0};
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double b = stored[i];
      const double err = std::abs(b - truth[i]) / brightest;
      sum2 += err * err;
      worst = std::max(worst, err);
      if (i < 2) {
        reported[i] = err;
        own[i] = std::abs(b - truth[i]) / truth[i];
      }
    }
    const double rms = std::sqrt(sum2 / double(points.size()));
    std::cout << "[ pipeline ] Cornell box feet, " << basis::kind_name(kind) << ", " << points.size()
              << " points: RMS " << rms << ", worst " << worst << ", at the two points " << reported[0]
              << " and " << reported[1] << " of the brightest floor value " << brightest
              << " (" << own[0] << " and " << own[1] << " of their own exact values " << truth[0]
              << " and " << truth[1] << ")\n";
    // Measured (linear, quadratic), with the fans at the feet (polar grids,
    // discontinuity_mesher.cpp, kFanSectorDegrees): RMS 0.0051, 0.00020;
    // worst 0.032, 0.0013; the point behind the tall block 0.00016, 0.00024
    // of the brightest value (2.5% and 3.6% of its own 0.00224), the one in
    // front 0.0050, 0.00016 (0.88%, 0.028% of its own 0.190). Before the
    // fans: RMS 0.031, 0.023; worst 0.26; behind the block 0.027, 0.029
    // (the stored value 5.1 and 5.4 times the exact one: the elements at
    // the apex span the fan's 15-degree sectors, across which the light's
    // limit at the apex goes from 0.056 to 0). Before the face planes and
    // the split DOFs at the feet: RMS 0.13, 0.12; behind the block 43 and
    // 28 times the exact value. The bounds are the measured values with a
    // margin of about 50% (meshing moves them by rounding only; the margin
    // is for changes in refinement), far below the values before the fans.
    // The linear worst, 0.032 at 3 mm, is in the innermost ring, where an
    // element touching the apex still spans a 5-degree sector.
    const bool linear = kind == basis::Kind::kLinear;
    EXPECT_LT(rms, linear ? 0.0075 : 0.0003);
    EXPECT_LT(own[0], 0.055);
    EXPECT_LT(own[1], linear ? 0.013 : 0.0005);
    EXPECT_LT(worst, linear ? 0.048 : 0.002);
  }
}

// A single panel (one polygon, no thickness) standing on the floor under a
// square lamp, at 25 degrees to the lamp's edges: its foot is one straight
// contact line whose two ends are fan apices (the EV wedges of the panel's
// vertical edges all pass through them). The stored solution, direct light
// only, against the exact back-projection on rings of points 3, 6 and 12 mm
// around both ends, on both sides of the panel; errors relative to the
// floor's brightest exact value there.
TEST(DiscontinuityPipeline, PanelStandingOnTheFloorDirectLightAtItsEnds) {
  Scene s = floor_and_lamp(0.3, 1.5);
  const double c = std::cos(25 * kPi / 180), sn = std::sin(25 * kPi / 180);
  const Vec3 foot0{-0.4 * c - 0.25 * sn, -0.4 * sn + 0.25 * c, 0}, foot1{0.4 * c - 0.25 * sn, 0.4 * sn + 0.25 * c, 0};
  test::add_face(s, {foot0, foot1, foot1 + Vec3{0, 0, 0.6}, foot0 + Vec3{0, 0, 0.6}}, 0, 2);
  const int floor = 0;
  std::vector<Vec3> points;
  for (const Vec3& foot : {foot0, foot1})
    for (double r : {0.003, 0.006, 0.012})
      for (int k = 0; k < 24; ++k)
        points.push_back(foot + Vec3{std::cos((k + 0.5) * kPi / 12), std::sin((k + 0.5) * kPi / 12), 0} * r);
  const std::vector<double> truth = exact_direct_green(s, floor, points);
  const double brightest = *std::max_element(truth.begin(), truth.end());
  for (const basis::Kind kind : {basis::Kind::kLinear, basis::Kind::kQuadratic}) {
    const auto [stored, elements] = stored_direct_green(s, floor, kind, points);
    double sum2 = 0, worst = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
      const double err = std::abs(stored[i] - truth[i]) / brightest;
      sum2 += err * err;
      worst = std::max(worst, err);
    }
    const double rms = std::sqrt(sum2 / double(points.size()));
    std::cout << "[ pipeline ] panel's ends, " << basis::kind_name(kind) << ", " << points.size()
              << " points: RMS " << rms << ", worst " << worst << " of the brightest value " << brightest
              << ", " << elements << " elements\n";
    // Measured (linear, quadratic): RMS 0.0030, 0.0012; worst 0.018, 0.0086
    // (innermost ring). Before the free end of a contact line was an apex
    // (fan_grids.cpp): RMS 0.066, 0.052; worst 0.33, 0.28, the elements at
    // each end spanning the fan of the panel edge's wedges. The bounds are
    // the measured values with a margin of 50%, as in the test above, and
    // fifteen times under the values without the fans.
    const bool linear = kind == basis::Kind::kLinear;
    EXPECT_LT(rms, linear ? 0.0045 : 0.0018);
    EXPECT_LT(worst, linear ? 0.027 : 0.013);
  }
}

// ---------------------------------------------------------------------------
// Solving on the discontinuity mesh.

TEST(DiscontinuityPipeline, FurnaceWithFloatingBlock) {
  // Closed cube of inward faces and a floating block inside, every face
  // rho = 0.5 and E = 1: B = E / (1 - rho) = 2 everywhere. Every face is an
  // emitter, and the block shadows walls from walls, so the discontinuity
  // mesh has critical curves on the walls and on the block.
  Scene s;
  const int m = test::add_material(s, "furnace", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, m, 0);
  test::add_box(s, {0.3, 0.3, 0.1}, {0.6, 0.7, 0.4}, false, m, 1);
  RunOptions o;
  o.basis = basis::Kind::kConstant;
  o.mesh = "discontinuity";
  // Coarser than furnace_test.cpp's 1/5: the critical curves add elements
  // (1224 here), and the form-factor matrix grows as their square.
  o.max_edge = 1.0 / 3;
  o.transport.direct = transport::DirectMode::kExact;
  const Solution sol = run(s, o);
  ASSERT_TRUE(sol.converged);
  EXPECT_GT(sol.critical.size(), 0u);
  double worst = 0, mean = 0;
  for (const Rgb& b : sol.radiosity) {
    worst = std::max(worst, std::abs(b[0] - 2.0) / 2.0);
    mean += std::abs(b[0] - 2.0) / 2.0;
  }
  mean /= double(sol.radiosity.size());
  std::cout << "[ pipeline ] furnace on the discontinuity mesh: " << sol.critical.size()
            << " critical segments, " << sol.mesh.elements.size() << " elements, worst |B - 2| / 2 "
            << worst << ", mean " << mean << ", " << sol.seconds.total << " s\n";
  // The direct term (E = 1 from every face) is exact by back-projection;
  // only the ray-sampled interreflection factors carry noise, so the row
  // sums of rho F miss 0.5 by the visibility sampling error. 0.2% is the
  // furnace requirement of the engine (tests/pipeline/furnace_test.cpp).
  EXPECT_LT(worst, 0.002) << "largest relative deviation from B = 2";
}

// True if x sees every emitter of the scene whole: the exact visible form
// factor (back-projection) equals Lambert's unoccluded one. 1e-9 relative:
// both are closed forms evaluated in doubles (rounding ~1e-14); an occluder
// that hides even 1e-9 of the lamp is a shadow.
bool fully_lit(const Scene& s, const transport::ExactDirect& exact, const Vec3& x, int receiver,
               const std::vector<int>& emitters) {
  const Vec3& n = s.faces[std::size_t(receiver)].normal;
  for (int e : emitters) {
    const double open = point_polygon_form_factor(x, n, s.faces[std::size_t(e)].vertices);
    if (open <= 0) continue;
    if (exact.visible_form_factor(x, n, receiver, e) < open * (1 - 1e-9)) return false;
  }
  return true;
}

std::vector<int> emitting_faces(const Scene& s) {
  std::vector<int> out;
  for (std::size_t f = 0; f < s.faces.size(); ++f)
    if (s.material_of(int(f)).emits()) out.push_back(int(f));
  return out;
}

// What the Cornell test needs of one mesh's floor. The support of a Gouraud
// value: b(x) blends the vertex values of x's element, each the area-weighted
// mean of the element values around that vertex, each the solution at that
// element's centroid; so b(x) depends on the light at exactly those
// centroids. lit_and_interior() is false if one of them is in a shadow (not
// fully lit), or if a vertex of x's element lies on the face's boundary
// (there the mean is one-sided, an O(h) bias of each mesh's own boundary
// elements, not a property of the function). display_error_of_direct() is
// the error of that same Gouraud reconstruction applied to the exact direct
// part rho H_direct (exact at the centroids, as in the solve): what the
// display basis alone adds at x.
class FloorField {
 public:
  FloorField(const Scene& s, const transport::ExactDirect& exact, const mesh::Mesh& m, int face)
      : scene(s), exact(exact), mesh(m), dofs(basis::linear_dofs(m)), face(face),
        around(m.vertices.size()) {
    const std::vector<int> emitters = emitting_faces(s);
    const Face& f = s.faces[std::size_t(face)];
    const Rgb rho = s.material_of(face).reflectance;
    lit.assign(m.elements.size(), 0);
    direct.assign(m.elements.size(), Rgb());
    for (int i : m.face_elements[std::size_t(face)]) {
      const Vec3& c = m.elements[std::size_t(i)].centroid;
      for (int v : m.elements[std::size_t(i)].v) around[std::size_t(v)].push_back(i);
      lit[std::size_t(i)] = fully_lit(s, exact, c, face, emitters);
      direct[std::size_t(i)] = rho * exact.irradiance(c, f.normal, face);
    }
    direct_at_vertices = basis::dof_averages(m, dofs, direct);
    // 1e-12 of the face: boundary vertices are on it up to rounding.
    const double tol = 1e-12 * polygon_diameter(f.vertices);
    on_boundary.assign(m.vertices.size(), 0);
    for (int v : m.face_vertices[std::size_t(face)])
      on_boundary[std::size_t(v)] =
          distance_to_boundary(f.local, m.vertices[std::size_t(v)].local) < tol;
  }

  bool lit_and_interior(const basis::Location& at) const {
    if (at.element < 0) return false;
    for (int v : mesh.elements[std::size_t(at.element)].v) {
      if (on_boundary[std::size_t(v)]) return false;
      for (int i : around[std::size_t(v)])
        if (!lit[std::size_t(i)]) return false;
    }
    return true;
  }

  Rgb display_error_of_direct(const basis::Location& at, const Vec3& x) const {
    const Rgb shown = basis::evaluate(basis::Kind::kGouraud, dofs, direct, direct_at_vertices, at);
    const Face& f = scene.faces[std::size_t(face)];
    return shown - scene.material_of(face).reflectance * exact.irradiance(x, f.normal, face);
  }

 private:
  const Scene& scene;
  const transport::ExactDirect& exact;
  const mesh::Mesh& mesh;
  basis::Dofs dofs;
  int face;
  std::vector<std::vector<int>> around;  // elements of the face around each vertex
  std::vector<char> lit, on_boundary;
  std::vector<Rgb> direct, direct_at_vertices;
};

TEST(DiscontinuityPipeline, CornellBoxAgreesWithUniformMeshOutsideShadows) {
  const Scene s = load("scenes/cornell_box.json");
  RunOptions o;
  o.basis = basis::Kind::kGouraud;
  o.transport.direct = transport::DirectMode::kExact;
  o.mesh = "discontinuity";
  const Solution d = run(s, o);
  o.mesh = "uniform";
  const Solution u = run(s, o);

  // Sane statistics.
  EXPECT_GT(d.critical.size(), 0u);
  EXPECT_GT(d.discontinuity.curves.wedges, 0u);
  EXPECT_EQ(d.discontinuity.mesh.segments, d.critical.size());
  EXPECT_EQ(d.discontinuity.mesh.unsnapped_faces, 0u);
  EXPECT_GT(d.discontinuity.mesh.arrangement_faces, s.faces.size());
  EXPECT_TRUE(d.converged);
  EXPECT_TRUE(u.converged);
  EXPECT_LE(d.residual, o.solver.tolerance);
  EXPECT_GT(d.mesh.elements.size(), u.mesh.elements.size());  // the curves add elements
  EXPECT_TRUE(u.critical.empty());

  const int floor = face_of_object(s, "floor");
  ASSERT_GE(floor, 0);
  const Face& f = s.faces[std::size_t(floor)];
  const transport::ExactDirect exact(s);
  const FloorField df(s, exact, d.mesh, floor), uf(s, exact, u.mesh, floor);
  const basis::Locator dl(d.mesh, s.faces.size()), ul(u.mesh, s.faces.size());
  double lo_x = INFINITY, lo_y = INFINITY, hi_x = -INFINITY, hi_y = -INFINITY;
  for (const Vec2& p : f.local) {
    lo_x = std::min(lo_x, p.x), lo_y = std::min(lo_y, p.y);
    hi_x = std::max(hi_x, p.x), hi_y = std::max(hi_y, p.y);
  }
  // A 40 x 40 grid over the floor, compared where both values are free of
  // shadows and of the boundary. Relative differences, worst over channels.
  int compared = 0, skipped = 0;
  double worst = 0, mean = 0, worst_corrected = 0, worst_display_d = 0, worst_display_u = 0;
  Vec3 worst_at;
  constexpr int kGrid = 40;
  for (int i = 0; i < kGrid; ++i)
    for (int j = 0; j < kGrid; ++j) {
      const Vec2 q(lo_x + (hi_x - lo_x) * (i + 0.5) / kGrid,
                   lo_y + (hi_y - lo_y) * (j + 0.5) / kGrid);
      if (!point_in_polygon(f.local, q)) continue;
      const basis::Location at_d = dl.locate(floor, q), at_u = ul.locate(floor, q);
      if (!df.lit_and_interior(at_d) || !uf.lit_and_interior(at_u)) {
        ++skipped;
        continue;
      }
      const Vec3 x = f.frame.to_world(q);
      const Rgb bd =
          basis::evaluate(basis::Kind::kGouraud, d.dofs, d.radiosity, d.nodal_radiosity, at_d);
      const Rgb bu =
          basis::evaluate(basis::Kind::kGouraud, u.dofs, u.radiosity, u.nodal_radiosity, at_u);
      const Rgb ed = df.display_error_of_direct(at_d, x), eu = uf.display_error_of_direct(at_u, x);
      for (int c = 0; c < 3; ++c) {
        const double rel = std::abs(bd[c] - bu[c]) / bu[c];
        if (rel > worst) worst = rel, worst_at = x;
        mean += rel / 3;
        worst_corrected =
            std::max(worst_corrected, std::abs((bd[c] - ed[c]) - (bu[c] - eu[c])) / bu[c]);
        worst_display_d = std::max(worst_display_d, std::abs(ed[c]) / bu[c]);
        worst_display_u = std::max(worst_display_u, std::abs(eu[c]) / bu[c]);
      }
      ++compared;
    }
  mean /= std::max(compared, 1);
  std::cout << "[ pipeline ] Cornell box: " << d.critical.size() << " critical segments, "
            << d.discontinuity.mesh.arrangement_faces << " regions, " << d.mesh.elements.size()
            << " discontinuity elements vs " << u.mesh.elements.size() << " uniform (max_edge "
            << d.max_edge << "); " << compared << " lit floor points compared (" << skipped
            << " skipped: shadow or boundary in their support). Gouraud b(x): worst relative "
               "difference "
            << worst << " at " << worst_at << ", mean " << mean
            << "; the Gouraud display of the exact direct light alone errs by up to "
            << worst_display_d << " (discontinuity) and " << worst_display_u
            << " (uniform); less that display error, the solutions differ by at most "
            << worst_corrected << ". Seconds: " << d.seconds.total << " + " << u.seconds.total
            << "\n";
  auto record = [](const std::string& key, double value) {
    std::ostringstream text;
    text << value;
    ::testing::Test::RecordProperty(key, text.str());
  };
  RecordProperty("cornell_lit_points_compared", compared);
  record("cornell_worst_relative_difference", worst);
  record("cornell_worst_difference_less_display_error", worst_corrected);
  EXPECT_GE(compared, 50);  // the test compares something
  EXPECT_GT(skipped, 50);   // and the shadows are really there
  // Both meshes solve the same system where B is smooth: the direct part is
  // exact at every collocation point, the interreflected part carries the
  // noise of the ray-sampled form factors (a few tenths of a percent in the
  // furnace) on two different sets of points. So, less what the Gouraud
  // display adds to the exact direct light (computed above for each mesh),
  // they agree within 2%: measured 1.3% at most.
  EXPECT_LT(worst_corrected, 0.02);
  // The displayed values themselves are recorded, not asserted: measured
  // 3.9% at worst (red channel, at (0.394, 0, 0.091), near the light's foot
  // where B falls fastest). The area-weighted vertex means of the Gouraud
  // display are a first-order reconstruction, O(h |grad B|) wherever the ring
  // of centroids around a vertex is not centred on it: on the exact direct
  // light alone they err by up to 1.4% (discontinuity) and 2.7% (uniform)
  // here with h = 6 cm, with signs that differ between the meshes. A 2% bound
  // on the raw difference would be below the display basis's own error, so
  // the comparison that tests the meshes is the corrected one above.
}

// ---------------------------------------------------------------------------
// Accuracy of the direct light with constant elements.

// 7-point triangle rule (Dunavant 1985, degree 5): barycentrics and weights.
struct QuadraturePoint {
  double a, b, c, w;
};
const std::array<QuadraturePoint, 7> kDunavant7 = {{
    {1.0 / 3, 1.0 / 3, 1.0 / 3, 0.225},
    {0.0597158717897698, 0.4701420641051151, 0.4701420641051151, 0.1323941527885062},
    {0.4701420641051151, 0.0597158717897698, 0.4701420641051151, 0.1323941527885062},
    {0.4701420641051151, 0.4701420641051151, 0.0597158717897698, 0.1323941527885062},
    {0.7974269853530873, 0.1012865073234563, 0.1012865073234563, 0.1259391805448271},
    {0.1012865073234563, 0.7974269853530873, 0.1012865073234563, 0.1259391805448271},
    {0.1012865073234563, 0.1012865073234563, 0.7974269853530873, 0.1259391805448271},
}};

struct L2Error {
  double error = 0, norm = 0;  // sqrt of the integrals of (B_h - B)^2 and B^2
  int elements = 0;
  double relative() const { return error / norm; }
};

// Over one face, the L2 distance between the element values (constant
// basis) and the exact B = E + rho H_direct, with the 7-point rule on each
// element split into 4^levels similar sub-triangles.
L2Error direct_l2_error(const Scene& s, const transport::ExactDirect& exact, const Solution& sol,
                        int face, int levels) {
  const Face& f = s.faces[std::size_t(face)];
  const scene::Material& mat = s.material_of(face);
  L2Error r;
  double err2 = 0, norm2 = 0;
  for (int i : sol.mesh.face_elements[std::size_t(face)]) {
    const mesh::Element& e = sol.mesh.elements[std::size_t(i)];
    const double bh = sol.radiosity[std::size_t(i)][0];
    std::vector<std::array<Vec3, 3>> parts = {{sol.mesh.vertices[std::size_t(e.v[0])].position,
                                               sol.mesh.vertices[std::size_t(e.v[1])].position,
                                               sol.mesh.vertices[std::size_t(e.v[2])].position}};
    for (int l = 0; l < levels; ++l) {
      std::vector<std::array<Vec3, 3>> next;
      for (const auto& t : parts) {
        const Vec3 m01 = (t[0] + t[1]) * 0.5, m12 = (t[1] + t[2]) * 0.5, m20 = (t[2] + t[0]) * 0.5;
        next.push_back({t[0], m01, m20});
        next.push_back({m01, t[1], m12});
        next.push_back({m20, m12, t[2]});
        next.push_back({m01, m12, m20});
      }
      parts = std::move(next);
    }
    for (const auto& t : parts) {
      const double area = 0.5 * length(cross(t[1] - t[0], t[2] - t[0]));
      for (const QuadraturePoint& q : kDunavant7) {
        const Vec3 x = t[0] * q.a + t[1] * q.b + t[2] * q.c;
        const double b =
            mat.exitance[0] + mat.reflectance[0] * exact.irradiance(x, f.normal, face)[0];
        err2 += q.w * area * (bh - b) * (bh - b);
        norm2 += q.w * area * b * b;
      }
    }
    ++r.elements;
  }
  r.error = std::sqrt(err2);
  r.norm = std::sqrt(norm2);
  return r;
}

// L2 error of the direct light over the floor, constant elements, on the
// discontinuity mesh and on a uniform mesh with as many floor elements.
struct L2Pair {
  double discontinuity = 0, uniform = 0;
  int elements = 0;
};
L2Pair direct_l2_pair(const char* scene_file) {
  const Scene s = load(scene_file);
  const int floor = face_of_object(s, "floor");
  EXPECT_GE(floor, 0);
  RunOptions o;
  o.basis = basis::Kind::kConstant;
  o.transport.direct = transport::DirectMode::kExact;
  o.transport.direct_only = true;
  o.mesh = "discontinuity";
  o.max_edge = mesh::default_max_edge(s);  // chosen before measuring: the engine's default
  const Solution d = run(s, o);
  const int nd = int(d.mesh.face_elements[std::size_t(floor)].size());
  // The uniform mesh with the fewest floor elements that is not below nd:
  // max_edge scanned down from 2 h in steps of 2% (uniform_mesh is cheap).
  double hu = 2 * o.max_edge;
  int nu = 0;
  for (; hu > 0.01 * o.max_edge; hu *= 0.98) {
    nu = int(mesh::uniform_mesh(s, hu).face_elements[std::size_t(floor)].size());
    if (nu >= nd) break;
  }
  o.mesh = "uniform";
  o.max_edge = hu;
  const Solution u = run(s, o);
  EXPECT_EQ(int(u.mesh.face_elements[std::size_t(floor)].size()), nu);
  const transport::ExactDirect exact(s);
  // One level of splitting (4 x 7 points per element): the integrals agree
  // with 16 x 7 and 64 x 7 points to 6 digits on both meshes (measured), the
  // quadrature is converged far below the difference being measured.
  const L2Error ed = direct_l2_error(s, exact, d, floor, 1),
                eu = direct_l2_error(s, exact, u, floor, 1);
  std::cout << "[ pipeline ] direct-light L2 error over the floor of " << scene_file
            << ", constant elements: "
            << "discontinuity mesh " << ed.relative() << " (" << nd << " floor elements, max_edge "
            << d.max_edge << "), uniform mesh " << eu.relative() << " (" << nu
            << " floor elements, max_edge " << hu << ")\n";
  return {ed.relative(), eu.relative(), nd};
}

// Scene (b), a distant small light: the shadow edge is nearly degree 0 (a
// 3 mm penumbra), which a uniform mesh of constant elements can only
// staircase. Following the critical curves must pay here even with constant
// elements.
TEST(DiscontinuityPipeline, DirectLightL2ErrorBelowUniformMeshForSharpShadows) {
  const L2Pair b = direct_l2_pair("scenes/paper_b_distant_light.json");
  RecordProperty("l2_discontinuity_b", std::to_string(b.discontinuity));
  RecordProperty("l2_uniform_b", std::to_string(b.uniform));
  EXPECT_LT(b.discontinuity, b.uniform);
}

// Scene (a), a nearby square light: a wide, smooth penumbra with degree-2
// curves only. Measured 6.86% (discontinuity) against 6.50% (uniform) at 934
// and 936 floor elements: with constant elements the discontinuity mesh does
// not pay here. That is Heckbert's own lesson (1992, section 1.3: "neither
// technique, by itself, gives significantly better results"); the mesh spends
// its elements in the thin regions between curves and keeps 0.375 m elements
// on the lit floor, where the constant basis's O(h |grad B|) error dominates.
// Recorded, and held to "not much worse" (within 25%, measured 6%), so a
// regression of the mesher shows; the linear elements of the next stage are
// what must make this case win.
TEST(DiscontinuityPipeline, DirectLightL2ErrorSmoothPenumbraConstantElements) {
  const L2Pair a = direct_l2_pair("scenes/paper_a_square_light.json");
  RecordProperty("l2_discontinuity_a", std::to_string(a.discontinuity));
  RecordProperty("l2_uniform_a", std::to_string(a.uniform));
  EXPECT_LT(a.discontinuity, 1.25 * a.uniform);
}

// ---------------------------------------------------------------------------
// Random small scenes. The tests that have found crashes and hangs in the
// mesher come last, so that a crash ends the test program after the others
// have run.

// A polygon given in its own plane, placed in space: spun by `spin` about
// its normal, tilted about x then y, moved to `centre`; reversed if `flip`.
std::vector<Vec3> place(const std::vector<Vec2>& poly, const Vec3& centre, double spin,
                        double tilt_x, double tilt_y, bool flip) {
  std::vector<Vec3> out;
  const double cs = std::cos(spin), ss = std::sin(spin), cx = std::cos(tilt_x),
               sx = std::sin(tilt_x), cy = std::cos(tilt_y), sy = std::sin(tilt_y);
  for (const Vec2& p : poly) {
    Vec3 q(cs * p.x - ss * p.y, ss * p.x + cs * p.y, 0);
    q = Vec3(q.x, cx * q.y - sx * q.z, sx * q.y + cx * q.z);
    q = Vec3(cy * q.x + sy * q.z, q.y, -sy * q.x + cy * q.z);
    out.push_back(q + centre);
  }
  if (flip) std::reverse(out.begin(), out.end());
  return out;
}

// A triangle or quad with perturbed corners, counter-clockwise around the
// origin (star-shaped about it, hence simple).
std::vector<Vec2> random_polygon(Rng& rng, int corners, double radius) {
  std::vector<Vec2> out;
  const double start = 2 * kPi * rng.uniform();
  for (int k = 0; k < corners; ++k) {
    const double a = start + 2 * kPi * (k + 0.3 * (rng.uniform() - 0.5)) / corners;
    const double r = radius * (0.7 + 0.6 * rng.uniform());
    out.push_back({r * std::cos(a), r * std::sin(a)});
  }
  return out;
}

double lowest(const std::vector<Vec3>& poly) {
  double z = INFINITY;
  for (const Vec3& p : poly) z = std::min(z, p.z);
  return z;
}

std::vector<Vec3> shifted(std::vector<Vec3> poly, const Vec3& d) {
  for (Vec3& p : poly) p += d;
  return poly;
}

// The near-degenerate arrangement of a random scene, by seed: 60% general
// position, 10% each of the others (they cost 2 to 7 times as much to mesh,
// measured, and the test must stay fast).
enum class RandomKind {
  kGeneral,         // general position
  kNearlyParallel,  // a second occluder with an edge nearly parallel to an edge of the
                    // first (1e-9 to 1e-3 rad) and close to it (1e-9 to 1e-2 in its plane)
  kNearlyTouching,  // the lowest corner of an occluder 0, 1e-12, 1e-9 or 1e-6 above the floor
  kSmallRotation,   // a second occluder that is the first turned by 1e-10 to 1e-5 rad
                    // about the vertical, at the same height or 1e-9 or 0.05 higher
  kParallelToLamp,  // an occluder edge within 1e-9 to 1e-3 rad of parallel to a lamp edge
};

RandomKind kind_of(std::uint64_t seed) {
  switch (seed % 10) {
    case 6:
      return RandomKind::kNearlyParallel;
    case 7:
      return RandomKind::kNearlyTouching;
    case 8:
      return RandomKind::kSmallRotation;
    case 9:
      return RandomKind::kParallelToLamp;
    default:
      return RandomKind::kGeneral;
  }
}

const char* kind_name(RandomKind kind) {
  switch (kind) {
    case RandomKind::kNearlyParallel:
      return "nearly parallel edges";
    case RandomKind::kNearlyTouching:
      return "nearly touching";
    case RandomKind::kSmallRotation:
      return "small rotation";
    case RandomKind::kParallelToLamp:
      return "parallel to the lamp";
    default:
      return "general position";
  }
}

// Each polygon starts at its lexicographically smallest vertex, as the scene
// loader writes every face (scene/merge.cpp): a scene saved to a data file
// then loads bit for bit equal to the one built here.
void add_canonical_face(Scene& s, std::vector<Vec3> vertices, int material, int object) {
  std::rotate(vertices.begin(),
              std::min_element(vertices.begin(), vertices.end(),
                               [](const Vec3& a, const Vec3& b) {
                                 if (a.x != b.x) return a.x < b.x;
                                 if (a.y != b.y) return a.y < b.y;
                                 return a.z < b.z;
                               }),
              vertices.end());
  test::add_face(s, std::move(vertices), material, object);
}

// One random scene: a 2 x 2 floor, a small square or triangular lamp 1.5 to
// 2.5 above it facing down, one or two occluders (triangles or quads with
// perturbed corners, tilted by up to 0.2 rad, some facing down), arranged as
// kind_of(seed) says.
Scene random_scene(std::uint64_t seed) {
  Rng rng(seed);
  Scene s;
  test::add_material(s, "white", Rgb::all(0.5));
  test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  add_canonical_face(s, {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}}, 0, 0);
  const RandomKind kind = kind_of(seed);
  auto tiny = [&](double lo_exp, double hi_exp) {  // log-uniform in [10^lo, 10^hi]
    return std::pow(10.0, lo_exp + (hi_exp - lo_exp) * rng.uniform()) *
           (rng.uniform() < 0.5 ? -1 : 1);
  };
  const double height = 1.5 + rng.uniform();
  const double lamp_spin = 2 * kPi * rng.uniform();
  const int lamp_corners = rng.uniform() < 0.5 ? 3 : 4;
  std::vector<Vec2> lamp_shape;
  const double lamp_size = 0.05 + 0.25 * rng.uniform();
  if (lamp_corners == 4)
    lamp_shape = {{-lamp_size, -lamp_size},
                  {lamp_size, -lamp_size},
                  {lamp_size, lamp_size},
                  {-lamp_size, lamp_size}};
  else
    lamp_shape = random_polygon(rng, 3, lamp_size);
  const Vec3 lamp_centre(0.6 * (rng.uniform() - 0.5), 0.6 * (rng.uniform() - 0.5), height);
  add_canonical_face(s,
                     place(lamp_shape, lamp_centre, lamp_spin, 0.1 * (rng.uniform() - 0.5),
                           0.1 * (rng.uniform() - 0.5), true),
                     1, 1);

  const int corners = rng.uniform() < 0.5 ? 3 : 4;
  const std::vector<Vec2> shape = random_polygon(rng, corners, 0.1 + 0.4 * rng.uniform());
  const Vec3 centre(rng.uniform() - 0.5, rng.uniform() - 0.5, 0.2 + (height - 0.6) * rng.uniform());
  double spin = 2 * kPi * rng.uniform();
  if (kind == RandomKind::kParallelToLamp) {
    // Edge 0 of the shape along the lamp's edge 0, up to a tiny angle.
    const Vec2 e = shape[1] - shape[0], l = lamp_shape[1] - lamp_shape[0];
    // The lamp is reversed by place(): its edge 0 there runs from its last
    // corner; parallel lines either way.
    spin = lamp_spin + std::atan2(l.y, l.x) - std::atan2(e.y, e.x) + tiny(-9, -3);
  }
  const double tx = 0.4 * (rng.uniform() - 0.5), ty = 0.4 * (rng.uniform() - 0.5);
  std::vector<Vec3> first = place(shape, centre, spin, tx, ty, rng.uniform() < 0.3);
  if (kind == RandomKind::kNearlyTouching) {
    const double gaps[] = {0, 1e-12, 1e-9, 1e-6};
    first = shifted(first, {0, 0, gaps[int(4 * rng.uniform())] - lowest(first)});
  }
  add_canonical_face(s, first, 0, 2);

  const bool second = kind == RandomKind::kNearlyParallel || kind == RandomKind::kSmallRotation ||
                      rng.uniform() < 0.4;
  if (!second) return s;
  std::vector<Vec3> other;
  if (kind == RandomKind::kNearlyParallel) {
    // A triangle on edge 0 of the first, turned by a tiny angle and moved
    // off it by a tiny distance in the first's plane (roughly).
    const Vec3 a = first[0], b = first[1];
    const Vec3 along = normalize(b - a);
    const Vec3 normal = newell_normal(first) / length(newell_normal(first));
    const Vec3 side = cross(normal, along);
    const double turn = tiny(-9, -3), gap = std::abs(tiny(-9, -2));
    const Vec3 dir = along * std::cos(turn) + side * std::sin(turn);
    const Vec3 a2 = a - side * gap, b2 = a2 + dir * length(b - a);
    const Vec3 c2 = (a2 + b2) * 0.5 - side * (0.2 + 0.2 * rng.uniform());
    other = {a2, b2, c2};
    if (rng.uniform() < 0.5) other = shifted(other, {0, 0, std::abs(tiny(-9, -2))});
  } else if (kind == RandomKind::kSmallRotation) {
    const double turn = tiny(-10, -5);
    const double lifts[] = {0, 1e-9, 0.05};
    other = place(shape, centre + Vec3(0, 0, lifts[int(3 * rng.uniform())]), spin + turn, tx, ty,
                  false);
  } else {
    const std::vector<Vec2> shape2 =
        random_polygon(rng, rng.uniform() < 0.5 ? 3 : 4, 0.1 + 0.3 * rng.uniform());
    other =
        place(shape2,
              Vec3(rng.uniform() - 0.5, rng.uniform() - 0.5, 0.2 + (height - 0.6) * rng.uniform()),
              2 * kPi * rng.uniform(), 0.4 * (rng.uniform() - 0.5), 0.4 * (rng.uniform() - 0.5),
              rng.uniform() < 0.3);
  }
  add_canonical_face(s, other, 0, 3);
  return s;
}

// Coarse, so that elements come from the critical curves, not from the
// size bound: the arrangement of the segments is what is under test.
constexpr double kRandomMaxEdge = 0.75;

// Names the scene in progress when the test program dies, and turns a hang
// into a failure in bounded time: if one unit of work (begin() to the next
// begin() or to destruction) runs longer than the limit, it prints what it was
// and ends the program (a stuck CGAL refinement cannot be interrupted from
// inside the process); on SIGSEGV, SIGABRT, SIGBUS or SIGFPE it prints the
// unit's name before the signal takes its default course.
class SceneGuard {
 public:
  explicit SceneGuard(double limit_seconds) : limit(limit_seconds) {
    struct sigaction action = {};
    action.sa_handler = on_signal;
    sigemptyset(&action.sa_mask);
    for (std::size_t i = 0; i < kSignals.size(); ++i) sigaction(kSignals[i], &action, &saved[i]);
    thread = std::thread([this] { watch(); });
  }
  ~SceneGuard() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      done = true;
    }
    wake.notify_one();
    thread.join();
    for (std::size_t i = 0; i < kSignals.size(); ++i) sigaction(kSignals[i], &saved[i], nullptr);
    current_name[0] = '\0';
  }
  SceneGuard(const SceneGuard&) = delete;
  SceneGuard& operator=(const SceneGuard&) = delete;

  void begin(const std::string& what) {
    std::lock_guard<std::mutex> lock(mutex);
    current = what;
    started = std::chrono::steady_clock::now();
    const std::size_t n = std::min(what.size(), sizeof current_name - 1);
    std::memcpy(current_name, what.data(), n);
    current_name[n] = '\0';
  }

 private:
  static constexpr std::array<int, 4> kSignals = {SIGSEGV, SIGABRT, SIGBUS, SIGFPE};
  // Read by the signal handler: a plain buffer, written before each unit.
  static inline char current_name[256] = {};

  static void on_signal(int sig) {
    static const char prefix[] = "\nFAILURE: the test program died (signal) during ";
    [[maybe_unused]] ssize_t r = write(2, prefix, sizeof prefix - 1);
    r = write(2, current_name, std::strlen(current_name));
    r = write(2, "\n", 1);
    std::signal(sig, SIG_DFL);
    std::raise(sig);
  }

  void watch() {
    std::unique_lock<std::mutex> lock(mutex);
    while (!done) {
      wake.wait_for(lock, std::chrono::milliseconds(100));
      if (done || current.empty()) continue;
      const double seconds =
          std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
      if (seconds > limit) {
        std::cout << std::flush;
        std::cerr << "\nFAILURE: " << current << " did not finish in " << limit
                  << " s (hang); ending the test program" << std::endl;
        std::_Exit(3);
      }
    }
  }

  const double limit;
  std::array<struct sigaction, 4> saved{};
  std::mutex mutex;
  std::condition_variable wake;
  bool done = false;
  std::string current;
  std::chrono::steady_clock::time_point started;
  std::thread thread;
};

// Scenes that broke the pipeline, each with its story (tests/data/
// discontinuity_pipeline/*.json, the "story" key): the literal input, meshed
// at the random test's max_edge.
TEST(DiscontinuityPipeline, RegressionScenesFromData) {
  namespace fs = std::filesystem;
  std::vector<fs::path> files;
  for (const auto& e :
       fs::directory_iterator(fs::path(PENUMBRA_SOURCE_DIR) / "tests/data/discontinuity_pipeline"))
    if (e.path().extension() == ".json") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  ASSERT_FALSE(files.empty());
  // Healthy, each takes well under a second: ten means a hang.
  SceneGuard guard(10);
  for (const fs::path& path : files) {
    const std::string name = path.filename().string();
    guard.begin(name);
    const Scene s = scene::load_scene(path.string());
    const Validity v = mesh_and_check(s, name, kRandomMaxEdge);
    EXPECT_GT(v.segments, 0u) << name;
  }
  guard.begin("");
}

// The random scenes, meshed as the mesher alone does (lit false) or as a
// linear solve does, with layers sized by the exact direct light (lit true).
void random_scenes_mesh_validly(int kScenes, bool lit) {
  // The failures of the first few failing scenes are reported in full, the
  // rest only counted, so that every scene runs and the summary is complete.
  constexpr std::size_t kReported = 5;
  // No healthy scene takes half a second (the slowest is printed below); ten
  // seconds means the mesher is stuck.
  SceneGuard guard(10);
  const auto start = std::chrono::steady_clock::now();
  std::size_t segments = 0, elements = 0, samples = 0, with_segments = 0;
  double min_angle = 180, slowest = 0, worst_coverage = 0, mesh_seconds = 0;
  int slowest_seed = 0;
  std::vector<int> failing;  // seeds of the scenes that failed a check
  for (int seed = 1; seed <= kScenes; ++seed) {
    const Scene s = random_scene(std::uint64_t(seed));
    const std::string what = "random scene " + std::to_string(seed) + " (" +
                             kind_name(kind_of(std::uint64_t(seed))) + ")";
    guard.begin(what);
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<CriticalSegment> segs;
    mesh::Mesh m;
    ASSERT_NO_THROW({
      segs = discontinuity::critical_segments(s, {});
      m = lit ? lit_discontinuity_mesh(s, segs, kRandomMaxEdge)
              : mesh::discontinuity_mesh(s, segs, kRandomMaxEdge);
    }) << what;
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    mesh_seconds += dt;
    if (dt > slowest) slowest = dt, slowest_seed = seed;
    const Validity v = expect_valid(s, segs, m, what, failing.size() < kReported);
    segments += v.segments;
    elements += v.elements;
    samples += v.samples;
    with_segments += v.segments > 0;
    min_angle = std::min(min_angle, v.min_angle);
    worst_coverage = std::max(worst_coverage, v.worst_coverage);
    if (v.problems > 0) failing.push_back(seed);
  }
  guard.begin("");
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream seeds;
  for (int seed : failing) seeds << " " << seed;
  std::cout << "[ pipeline ] " << kScenes << " random scenes" << (lit ? " (layers)" : "") << ": "
            << segments << " segments, "
            << elements << " elements, " << samples << " segment samples, smallest angle "
            << min_angle << " degrees; " << seconds << " s, " << mesh_seconds
            << " s of it in critical_segments and discontinuity_mesh (slowest: scene "
            << slowest_seed << ", " << slowest << " s); farthest segment sample at "
            << worst_coverage << " of the coverage tolerance; " << failing.size()
            << " scenes failed:" << seeds.str() << "\n";
  std::ostringstream angle;
  angle << min_angle;
  const std::string suffix = lit ? "_layers" : "";
  ::testing::Test::RecordProperty("random_scenes_min_angle_degrees" + suffix, angle.str());
  ::testing::Test::RecordProperty("random_scenes_failed" + suffix, int(failing.size()));
  EXPECT_TRUE(failing.empty()) << failing.size() << " of " << kScenes
                               << " random scenes failed a check (the first " << kReported
                               << " reported above):" << seeds.str();
  // Most scenes cast a shadow on the floor (a scene whose occluder misses
  // the lamp's cone casts none).
  EXPECT_GT(with_segments, std::size_t(kScenes * 3 / 4));
}

TEST(DiscontinuityPipeline, RandomSmallScenesMeshValidly) { random_scenes_mesh_validly(1000, false); }

// The same checks with layers across penumbra strips (the mesh of a linear
// solve): every back-projection of the light costs, so the first 200 scenes
// (about 7 s; the 1,000 take 33 s, and passed when measured).
TEST(DiscontinuityPipeline, RandomSmallScenesMeshValidlyWithLayers) {
  random_scenes_mesh_validly(200, true);
}


}  // namespace
}  // namespace penumbra::pipeline
