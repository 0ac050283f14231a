// Light leaking under resting objects, with and without contact curves
// (discontinuity/contact.h, docs/contact-curves.md), through the whole
// pipeline: pipeline::run with the discontinuity mesh, constant elements, direct
// light only, exact direct light at each element's centroid.
//
// Where an object stands on the floor and the floor outside is lit, the
// direct irradiance jumps at the contact line from the lit value to 0 (the
// object's faces block all light from under it): a degree-0 discontinuity.
// The light's own wedges do not follow that line: the wedge through a
// bottom edge of the object, beyond the edge, runs below the floor, so it
// meets the floor only on the edge itself, where the visibility pass sees
// the generator and emits nothing (wedge.cpp, kLambdaBand). Without contact
// curves the floor's elements straddle the line, and a straddling element
// whose centroid is outside, in the light, carries the lit value into the
// dark: a leak. These tests assert that the existing curves leave the line
// unmeshed, that the leak is then there, and that contact curves remove it.
//
// Oracles: the footprints and the dark sides are closed-form geometry; the
// umbra value is 0 (no light reaches there, which the exact back-projection
// of transport::ExactDirect confirms at every probe point), and the lit
// reference is the exact irradiance under the light.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <string>
#include <utility>
#include <vector>

#include "basis/basis.h"
#include "discontinuity/critical.h"
#include "geometry/polygon.h"
#include "mesh/mesh.h"
#include "pipeline/pipeline.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"

namespace penumbra::pipeline {
namespace {

using scene::Scene;

// A scene with a floor, the lines 1 mm on the dark side of its lit contact
// lines (where the leak shows), the contact lines themselves, and a point
// under the light for the lit reference value.
struct LeakScene {
  std::string name;
  Scene scene;
  int floor = -1;
  std::vector<std::pair<Vec3, Vec3>> dark_probes;
  std::vector<std::pair<Vec3, Vec3>> lit_probes;  // the dark probes mirrored across the line
  std::vector<std::pair<Vec3, Vec3>> contact_lines;
  Vec3 under_light;
};

// 1 mm: the millimetre of floor next to a resting object that a leak makes
// visibly bright; the scenes are in metres, a few metres wide.
constexpr double kMillimetre = 1e-3;

// A floor [-2, 2]^2 and a square lamp of side 0.4 facing down at height 2,
// centred at (lx, ly), off to the side of the objects.
LeakScene base_scene(const std::string& name, double lx, double ly, int& white) {
  LeakScene l;
  l.name = name;
  white = test::add_material(l.scene, "white", Rgb::all(0.5));
  const int lamp = test::add_material(l.scene, "lamp", Rgb::all(0), Rgb::all(10));
  l.floor = test::add_rect_z(l.scene, -2, 2, -2, 2, 0, true, white, 0);
  test::add_rect_z(l.scene, lx - 0.2, lx + 0.2, ly - 0.2, ly + 0.2, 2, false, lamp, 1);
  l.under_light = {lx, ly, 0};
  return l;
}

// An open box (no bottom face, like the Cornell box's blocks) standing on
// the floor, x in [x0, x1], y in [y0, y1], height 0.5, lit by the lamp at
// (1.0, 0.3): from above, at an angle, from the +x and +y sides. The floor
// is lit up to the +x and +y footprint edges and dark beyond the -x and -y
// ones, inside and outside (umbra), so only the +x and +y edges are
// discontinuities. Off-grid coordinates, so that no boundary split of the
// floor falls on a footprint line by chance.
LeakScene box_on_floor() {
  int white;
  LeakScene l = base_scene("box on the floor", 1.0, 0.3, white);
  const double x0 = -0.213, x1 = 0.261, y0 = -0.187, y1 = 0.243;
  const int first = int(l.scene.faces.size());
  test::add_box(l.scene, {x0, y0, 0}, {x1, y1, 0.5}, false, white, 2);
  l.scene.faces.erase(l.scene.faces.begin() + first);  // add_box's first face is the bottom
  const double m = kMillimetre;
  l.dark_probes = {{{x1 - m, y0 + m, 0}, {x1 - m, y1 - m, 0}},
                   {{x0 + m, y1 - m, 0}, {x1 - m, y1 - m, 0}}};
  l.lit_probes = {{{x1 + m, y0 + m, 0}, {x1 + m, y1 - m, 0}},
                  {{x0 + m, y1 + m, 0}, {x1 - m, y1 + m, 0}}};
  l.contact_lines = {{{x0, y0, 0}, {x1, y0, 0}},
                     {{x1, y0, 0}, {x1, y1, 0}},
                     {{x1, y1, 0}, {x0, y1, 0}},
                     {{x0, y1, 0}, {x0, y0, 0}}};
  return l;
}

// A wall of zero thickness (one polygon, facing the lamp; one-sided faces
// still block light from behind) in the plane x = 0.137, y in [-1, 1], from
// z = z0 to 1, lit from the +x side by the lamp at (1.0, 0). Standing on
// the floor (z0 = 0), or crossing it (z0 < 0: its bottom edge is under the
// floor and no edge of anything lies on the floor line). The floor on the
// -x side next to the wall is in the wall's umbra.
LeakScene wall_on_floor(double z0) {
  int white;
  LeakScene l = base_scene(z0 == 0 ? "wall standing on the floor" : "wall crossing the floor", 1.0,
                           0.0, white);
  const double x = 0.137;
  test::add_face(l.scene, {{x, -1, z0}, {x, 1, z0}, {x, 1, 1}, {x, -1, 1}}, white, 2);
  l.dark_probes = {{{x - kMillimetre, -0.9, 0}, {x - kMillimetre, 0.9, 0}}};
  l.lit_probes = {{{x + kMillimetre, -0.9, 0}, {x + kMillimetre, 0.9, 0}}};
  l.contact_lines = {{{x, -1, 0}, {x, 1, 0}}};
  return l;
}

Solution solve_direct(const Scene& s, bool contact) {
  RunOptions o;
  o.mesh = "discontinuity";
  o.basis = basis::Kind::kConstant;
  o.transport.direct = transport::DirectMode::kExact;
  o.transport.direct_only = true;
  o.critical.contact = contact;
  return run(s, o);
}

constexpr int kProbesPerLine = 400;

// The largest direct irradiance of the solution (red channel; the scene is
// grey) at the probe points: the value of the element holding each point.
double worst_dark_value(const LeakScene& l, const Solution& sol) {
  const basis::Locator locator(sol.mesh, l.scene.faces.size());
  const Frame& frame = l.scene.faces[std::size_t(l.floor)].frame;
  double worst = 0;
  for (const auto& [p, q] : l.dark_probes)
    for (int k = 0; k <= kProbesPerLine; ++k) {
      const Vec3 x = p + (q - p) * (double(k) / kProbesPerLine);
      const basis::Location at = locator.locate(l.floor, frame.to_local(x));
      worst = std::max(worst, sol.irradiance[std::size_t(at.element)][0]);
    }
  return worst;
}

// Any element edge, for covered_fraction.
constexpr int kAnyEdge = -100;

// Fraction of the points along the contact lines (ends excluded) that lie on
// an element edge of the floor with the given degree (Element::edge_degree,
// or kAnyEdge): within 1e-9 of the scene diameter of it (the mesher's
// snapping moves a curve by at most that, mesh.h kSnapTolerance).
double covered_fraction(const LeakScene& l, const mesh::Mesh& m, int degree) {
  const double tol = 1e-9 * l.scene.diameter();
  const Frame& frame = l.scene.faces[std::size_t(l.floor)].frame;
  int covered = 0, total = 0;
  for (const auto& [p, q] : l.contact_lines)
    for (int k = 1; k < 100; ++k) {
      const Vec2 x = frame.to_local(p + (q - p) * (k / 100.0));
      ++total;
      bool on = false;
      for (int e : m.face_elements[std::size_t(l.floor)]) {
        const mesh::Element& el = m.elements[std::size_t(e)];
        for (int j = 0; j < 3 && !on; ++j)
          on = (degree == kAnyEdge || el.edge_degree[std::size_t(j)] == degree) &&
               distance_to_segment(x, m.vertices[std::size_t(el.v[std::size_t(j)])].local,
                                   m.vertices[std::size_t(el.v[std::size_t((j + 1) % 3)])].local) <=
                   tol;
        if (on) break;
      }
      covered += on;
    }
  return double(covered) / total;
}

std::vector<LeakScene> leak_scenes() {
  std::vector<LeakScene> out;
  out.push_back(box_on_floor());
  out.push_back(wall_on_floor(0));
  out.push_back(wall_on_floor(-0.3));
  return out;
}

TEST(ContactLeak, ProbesAreInTheUmbraAndTheFloorOutsideIsLit) {
  // The oracle for the tests below: by exact back-projection, every probe
  // point receives nothing, and the reference point under the lamp a lot.
  for (const LeakScene& l : leak_scenes()) {
    const transport::ExactDirect exact(l.scene);
    const Vec3 n = l.scene.faces[std::size_t(l.floor)].normal;
    const double lit = exact.irradiance(l.under_light, n, l.floor)[0];
    EXPECT_GT(lit, 0.1) << l.name;  // 10 W/m^2 through a form factor of ~0.0127
    for (const auto& [p, q] : l.dark_probes)
      for (int k = 0; k <= kProbesPerLine; k += 10) {
        const Vec3 x = p + (q - p) * (double(k) / kProbesPerLine);
        EXPECT_EQ(exact.irradiance(x, n, l.floor)[0], 0.0) << l.name << " at " << x;
      }
    // 1 mm across the contact lines from the probes, the floor is lit: the
    // lines are discontinuities. A tenth of the reference: the lamp is seen
    // at least partly from there (the box's +y side sees about half of it).
    for (const auto& [p, q] : l.lit_probes)
      for (int k = 0; k <= kProbesPerLine; k += 10) {
        const Vec3 x = p + (q - p) * (double(k) / kProbesPerLine);
        EXPECT_GT(exact.irradiance(x, n, l.floor)[0], 0.1 * lit) << l.name << " at " << x;
      }
  }
}

TEST(ContactLeak, LightCurvesLeaveTheContactLinesUnmeshed) {
  // What the light's EV and VE curves alone give: no element edge along the
  // contact lines (only their end points, where shadow edges start, are mesh
  // vertices). So the contact curves are not redundant here.
  for (const LeakScene& l : leak_scenes()) {
    const Solution without = solve_direct(l.scene, false);
    for (const auto& c : without.critical) EXPECT_NE(c.kind, discontinuity::CurveKind::kContact);
    // A sample point may fall where an element edge crosses the line, or on
    // an ordinary Delaunay edge that happens to join two shadow-edge ends on
    // the line (measured: 8% of the box's footprint, 0 for the walls); a
    // tenth is still far less than "along it".
    const double covered = covered_fraction(l, without.mesh, kAnyEdge);
    std::cout << "[ contact  ] " << l.name << " without contact curves: " << covered
              << " of the contact lines' sample points on element edges\n";
    EXPECT_LT(covered, 0.1) << l.name;
  }
}

TEST(ContactLeak, ContactLinesAreDegreeZeroElementEdges) {
  for (const LeakScene& l : leak_scenes()) {
    const Solution with = solve_direct(l.scene, true);
    std::size_t on_floor = 0;
    for (const auto& c : with.critical)
      on_floor += c.kind == discontinuity::CurveKind::kContact && c.face == l.floor;
    EXPECT_EQ(on_floor, l.contact_lines.size()) << l.name;
    EXPECT_EQ(covered_fraction(l, with.mesh, 0), 1.0) << l.name;
  }
}

TEST(ContactLeak, NoLightUnderRestingObjectsWithContactCurves) {
  for (const LeakScene& l : leak_scenes()) {
    const transport::ExactDirect exact(l.scene);
    const double lit =
        exact.irradiance(l.under_light, l.scene.faces[std::size_t(l.floor)].normal, l.floor)[0];
    const Solution with = solve_direct(l.scene, true);
    const Solution without = solve_direct(l.scene, false);
    const double leak_with = worst_dark_value(l, with), leak_without = worst_dark_value(l, without);
    std::cout << "[ contact  ] " << l.name << ": largest H 1 mm on the dark side " << leak_with
              << " with contact curves (" << with.mesh.elements.size() << " elements), "
              << leak_without << " without (" << without.mesh.elements.size()
              << " elements); lit reference " << lit << "\n";
    // With contact curves every probe is in an element wholly on the dark
    // side, whose centroid the exact back-projection finds fully hidden:
    // 0 up to rounding (seen: 0 and 7e-18). 1e-9 of the lit value allows for
    // rounding only.
    EXPECT_LE(leak_with, 1e-9 * lit) << l.name;
    // Without them, an element straddling the line carries light across:
    // more than a quarter of the lit value, clearly not rounding.
    EXPECT_GT(leak_without, 0.25 * lit) << l.name;
  }
}

// Regression (found by drawing the box's floor): the box's shadow edges
// start at its footprint's corners, but the wedge pass put their ends up to
// 1.4e-9 m off the corners (its bands are 1e-9 of the scene), more than the
// mesher merges (1e-10 of the floor's diameter, 5.7e-10 m). Each corner then
// held a feature a billionth of the scene wide, which Delaunay refinement
// resolved with a cascade of needles: the box's floor went from 622 to 1818
// elements and the smallest angle from 3.9 to 2e-7 degrees (the walls' the
// same). Fixed by moving such ends onto the contact segments
// (discontinuity::snap_to_contacts).
TEST(ContactLeak, ContactCurvesDoNotDegradeTheMesh) {
  for (const LeakScene& l : leak_scenes()) {
    const Solution with = solve_direct(l.scene, true);
    const Solution without = solve_direct(l.scene, false);
    // The contact lines' corners on the floor (the feet of the box's or the
    // wall's vertical edges) are fan apices, where the mesher puts a polar
    // grid max-edge / 2 in radius by design (discontinuity_mesher.cpp,
    // kFanRadius): the elements within that radius of a contact segment's
    // end (and a 10% margin) are not counted in either mesh.
    std::vector<Vec3> feet;
    for (const auto& c : with.critical)
      if (c.face == l.floor && c.kind == discontinuity::CurveKind::kContact) {
        const auto& frame = l.scene.faces[std::size_t(l.floor)].frame;
        feet.push_back(frame.to_world(c.a));
        feet.push_back(frame.to_world(c.b));
      }
    const double fan = 0.55 * with.max_edge;
    auto count = [&](const Solution& sol) {
      std::size_t n = 0;
      for (int i : sol.mesh.face_elements[std::size_t(l.floor)]) {
        const Vec3& c = sol.mesh.elements[std::size_t(i)].centroid;
        n += std::none_of(feet.begin(), feet.end(), [&](const Vec3& q) { return length(c - q) < fan; });
      }
      return n;
    };
    const std::size_t fw = count(with), fo = count(without);
    std::cout << "[ contact  ] " << l.name << ": floor elements away from the feet " << fw
              << " with contact curves, " << fo << " without ("
              << with.mesh.face_elements[std::size_t(l.floor)].size() << " and "
              << without.mesh.face_elements[std::size_t(l.floor)].size()
              << " in all); smallest angle " << with.mesh.min_angle_degrees << " and "
              << without.mesh.min_angle_degrees << " degrees\n";
    // A few lines more on the floor add some elements along them (measured:
    // 1% here, before the fans); a quarter more is far below the twofold to
    // threefold growth of the bug.
    EXPECT_LE(double(fw), 1.25 * double(fo)) << l.name;
    // The contact lines meet the shadow edges at angles no smaller than the
    // shadow edges make with each other here; half the angle of the mesh
    // without them leaves room for refinement's variations, and is four
    // orders of magnitude above the bug's.
    EXPECT_GE(with.mesh.min_angle_degrees, 0.5 * without.mesh.min_angle_degrees) << l.name;
  }
}

}  // namespace
}  // namespace penumbra::pipeline
