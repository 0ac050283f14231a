// Degenerate configurations (data files in tests/data/discontinuity/, each
// with its story in the "story" key), determinism across thread counts, and
// the Cornell box.
#include <gtest/gtest.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "discontinuity/critical.h"
#include "geometry/polygon.h"
#include "scene/scene.h"
#include "support/scenes.h"

namespace penumbra::discontinuity {
namespace {

namespace fs = std::filesystem;
using scene::Scene;

std::vector<fs::path> data_files() {
  std::vector<fs::path> out;
  for (const auto& e :
       fs::directory_iterator(fs::path(PENUMBRA_SOURCE_DIR) / "tests/data/discontinuity"))
    if (e.path().extension() == ".json") out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// Every segment is finite, of positive length, on a valid face and inside it.
void expect_well_formed(const Scene& s, const std::vector<CriticalSegment>& segs,
                        const std::string& what) {
  // Inside within 1e-7 of the scene diameter: end points are plane-polygon
  // intersections (exact up to ~1e-15 relative) or their projections onto a
  // coincidence line (off by at most the 1e-6 coplanarity tolerance times
  // the segment's slope, in practice far less); 1e-7 catches any end point
  // that escaped its face by a meaningful distance.
  const double tol = 1e-7 * s.diameter();
  for (const CriticalSegment& c : segs) {
    ASSERT_GE(c.face, 0) << what;
    ASSERT_LT(c.face, int(s.faces.size())) << what;
    EXPECT_TRUE(c.degree >= 0 && c.degree <= 2) << what;
    EXPECT_TRUE(std::isfinite(c.a.x) && std::isfinite(c.a.y) && std::isfinite(c.b.x) &&
                std::isfinite(c.b.y))
        << what;
    EXPECT_GT(length(c.b - c.a), 0) << what;
    const scene::Face& f = s.faces[std::size_t(c.face)];
    for (const Vec2& p : {c.a, c.b})
      EXPECT_TRUE(point_in_polygon(f.local, p) || distance_to_boundary(f.local, p) <= tol)
          << what << ": end point " << p << " outside face " << c.face << " by "
          << distance_to_boundary(f.local, p);
    if (c.kind == CurveKind::kContact || c.kind == CurveKind::kProximity) {
      // Contact and proximity curves (contact.h) have no emitter; the other
      // face is named.
      EXPECT_EQ(c.emitter, kNoEmitter) << what;
      EXPECT_EQ(c.degree, c.kind == CurveKind::kContact ? 0 : 1) << what;
      EXPECT_TRUE(c.occluder >= 0 && c.occluder < int(s.faces.size()) && c.occluder != c.face)
          << what;
    } else if (c.emitter >= 0) {
      EXPECT_TRUE(s.material_of(c.emitter).emits()) << what;
    } else {
      EXPECT_LT(-1 - c.emitter, int(s.point_lights.size())) << what;
      EXPECT_EQ(c.degree, 0) << what;
    }
  }
}

TEST(Degenerate, DataFilesFinishWithWellFormedSegments) {
  const auto files = data_files();
  ASSERT_GE(files.size(), 4u);
  for (const fs::path& p : files) {
    const Scene s = scene::load_scene(p.string());
    for (double t : {0.0, 0.01}) {
      CriticalOptions options;
      options.significance = t;
      CriticalStats stats;
      const auto segs = critical_segments(s, options, &stats);
      std::cout << "[ degenerate ] " << p.filename().string() << " T = " << t << ": "
                << stats.wedges << " wedges, " << segs.size() << " segments\n";
      EXPECT_FALSE(segs.empty()) << p;
      expect_well_formed(s, segs, p.filename().string());
    }
  }
}

// Occluder touching the receiver: the box standing on the floor casts its
// shadow from the contact lines outwards; nothing lands under the box
// (inside its footprint, where no light arrives anyway) from its own edges.
TEST(Degenerate, TouchingOccluderShadowStartsAtTheContact) {
  const Scene s = scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) +
                                    "/tests/data/discontinuity/occluder_touching_receiver.json");
  const auto segs = critical_segments(s, {});
  const int floor = 0;
  bool touches_contact = false;
  for (const CriticalSegment& c : segs) {
    if (c.face != floor) continue;
    for (const Vec2& p : {c.a, c.b}) {
      const Vec3 w = s.faces[floor].frame.to_world(p);
      // Strictly inside the open box's footprint [-0.6,-0.1] x [-0.2,0.25]:
      // light cannot get there; 1e-9 margin as for plane tolerance.
      const bool inside =
          w.x > -0.6 + 1e-9 && w.x < -0.1 - 1e-9 && w.y > -0.2 + 1e-9 && w.y < 0.25 - 1e-9;
      EXPECT_FALSE(inside) << "segment end " << w << " under the box";
      if (std::abs(w.x + 0.1) < 1e-9 || std::abs(w.y - 0.25) < 1e-9) touches_contact = true;
    }
  }
  EXPECT_TRUE(touches_contact);
}

// Regression (found by drawing the Cornell box's floor lines): the VE wedges
// of the tall block's top corner nearest the light, with the light's edges,
// reached the floor under the block. The lines from the part of the light
// edge that sees both side faces at that corner pass into the block at the
// corner itself; every face there meets the wedge plane along a single line,
// so the visibility pass saw nothing in the way, and the block has no bottom
// face to receive them from behind. Fixed by keeping a VE wedge's lines only
// where its vertex is on the silhouette seen from the emitter edge point.
TEST(Degenerate, NoCriticalSegmentUnderTheCornellBlocks) {
  const Scene s = scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json");
  const auto segs = critical_segments(s, {});
  // Block footprints (x, z) from scenes/cornell_box.obj.
  const std::vector<std::vector<Vec2>> blocks = {
      {{0.13, 0.065}, {0.082, 0.225}, {0.24, 0.272}, {0.29, 0.114}},
      {{0.423, 0.247}, {0.265, 0.296}, {0.314, 0.456}, {0.472, 0.406}}};
  // Shadow edges may end on a footprint's boundary, not inside it. They end
  // where the light point crosses a side face's plane, within the module's
  // edge-on band (1e-9 L) of it; projected through the block's corner to
  // the floor that band grows by the ratio of distances (about 1.5 here),
  // so ends land up to ~1.5e-9 L inside. 1e-7 L allows for that and still
  // catches what this test is for (lines reaching centimetres inside).
  const double margin = 1e-7 * s.diameter();
  int on_floor = 0;
  for (const CriticalSegment& c : segs) {
    if (s.faces[std::size_t(c.face)].object != s.faces[0].object) continue;  // the floor
    ++on_floor;
    for (double f : {0.0, 0.5, 1.0}) {
      const Vec3 w = s.faces[std::size_t(c.face)].frame.to_world(c.a + (c.b - c.a) * f);
      for (const auto& b : blocks)
        EXPECT_FALSE(point_in_polygon(b, {w.x, w.z}) &&
                     distance_to_boundary(b, {w.x, w.z}) > margin)
            << "floor segment point " << w << " under a block by "
            << distance_to_boundary(b, {w.x, w.z});
    }
  }
  EXPECT_GT(on_floor, 20);
}

bool same(const std::vector<CriticalSegment>& a, const std::vector<CriticalSegment>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t i = 0; i < a.size(); ++i) {
    const CriticalSegment &x = a[i], &y = b[i];
    if (x.face != y.face || !(x.a == y.a) || !(x.b == y.b) || x.degree != y.degree ||
        x.emitter != y.emitter || x.kind != y.kind || x.occluder != y.occluder ||
        x.vertex != y.vertex || x.edge != y.edge)
      return false;
  }
  return true;
}

// Two area lights, a point light and a few boxes: many units of work.
Scene busy_scene() {
  Scene s;
  const int white = test::add_material(s, "white", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, -2, 2, -2, 2, 0, true, white, 0);
  test::add_rect_z(s, -0.2, 0.1, -0.1, 0.15, 2, false, lamp, 1);
  test::add_face(s, {{1, 1, 1.8}, {0.6, 1.2, 1.9}, {0.9, 0.7, 1.85}}, lamp, 2);
  s.point_lights.push_back({{-0.8, 0.4, 1.5}, Rgb::all(2), "test light"});
  for (int i = 0; i < 5; ++i)
    for (int j = 0; j < 4; ++j) {
      const double x = -1 + 0.45 * i + 0.03 * j, y = -1 + 0.5 * j;
      test::add_box(s, {x, y, 0.05 * i}, {x + 0.2, y + 0.15 + 0.02 * i, 0.3 + 0.1 * j}, false,
                    white, 10 + i * 4 + j);
    }
  return s;
}

TEST(Determinism, SameOutputForOneAndTwoThreads) {
  std::vector<Scene> scenes;
  scenes.push_back(busy_scene());
  scenes.push_back(
      scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json"));
  for (const Scene& s : scenes) {
    std::vector<CriticalSegment> one, two;
    tbb::task_arena(1).execute([&] { one = critical_segments(s, {}); });
    tbb::task_arena(2).execute([&] { two = critical_segments(s, {}); });
    ASSERT_FALSE(one.empty());
    EXPECT_TRUE(same(one, two));
    EXPECT_TRUE(std::is_sorted(one.begin(), one.end(),
                               [](const auto& a, const auto& b) { return a.face < b.face; }));
    expect_well_formed(s, one, "determinism scene");
  }
}

TEST(CornellBox, CountsAndTiming) {
  const Scene s = scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/cornell_box.json");
  for (double t : {0.0, 0.01}) {
    CriticalOptions options;
    options.significance = t;
    CriticalStats stats;
    const auto segs = critical_segments(s, options, &stats);
    int by_degree[3] = {0, 0, 0}, contact = 0;
    for (const CriticalSegment& c : segs) {
      if (c.kind == CurveKind::kContact)
        ++contact;
      else
        ++by_degree[c.degree];
    }
    std::cout << "[ cornell  ] T = " << t << ": " << stats.wedges << " wedges, " << segs.size()
              << " segments (degree 0/1/2: " << by_degree[0] << "/" << by_degree[1] << "/"
              << by_degree[2] << ", contact " << contact << "), " << stats.candidate_pairs
              << " candidate pairs, " << stats.culled_pairs << " culled, " << stats.face_visits
              << " face visits, " << stats.seconds << " s\n";
    expect_well_formed(s, segs, "cornell box");
    EXPECT_GT(segs.size(), 50u);
    EXPECT_EQ(by_degree[0], 0);  // one area light, no point lights
    // The two blocks stand on the floor (no bottom faces): the four bottom
    // edges of each are its footprint on the floor. They touch nothing else.
    EXPECT_EQ(contact, 8);
    EXPECT_EQ(stats.contact_segments, 8u);
  }
}

}  // namespace
}  // namespace penumbra::discontinuity
