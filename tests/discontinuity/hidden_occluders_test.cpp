// Occluders that one face hides from the whole light are left out of the
// critical-curve pass (critical_culling.cpp, drop_hidden_faces): the oracle is
// the same pass with CriticalOptions::hidden_culls off, which builds the
// wedges of every occluder in front of each light; the segments must be
// the same bit for bit.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>

#include "discontinuity/critical.h"
#include "scene/generate.h"
#include "support/cli.h"
#include "support/scenes.h"

namespace penumbra::discontinuity {
namespace {

void expect_same(const std::vector<CriticalSegment>& with, const std::vector<CriticalSegment>& without) {
  ASSERT_EQ(with.size(), without.size());
  for (std::size_t i = 0; i < with.size(); ++i) {
    const CriticalSegment &x = with[i], &y = without[i];
    ASSERT_TRUE(x.face == y.face && x.a.x == y.a.x && x.a.y == y.a.y && x.b.x == y.b.x &&
                x.b.y == y.b.y && x.kind == y.kind && x.degree == y.degree &&
                x.emitter == y.emitter && x.occluder == y.occluder && x.vertex == y.vertex &&
                x.edge == y.edge && x.curve == y.curve && x.occluder2 == y.occluder2 &&
                x.edge2 == y.edge2)
        << "segment " << i;
  }
}

// A generated office (rooms behind walls with doors, luminaires in every
// room, furniture at arbitrary angles, a distant sun through windows): most
// of what a lamp has in front of it lies in other rooms.
TEST(HiddenOccluders, LeftOutWithoutChangingTheSegmentsOfAGeneratedOffice) {
  const scene::Scene s = test::generated_office(600);
  for (bool eee : {false, true}) {
    SCOPED_TRACE(eee ? "with EEE" : "without EEE");
    CriticalOptions on, off;
    on.eee = off.eee = eee;
    off.hidden_culls = false;
    CriticalStats son, soff;
    const auto with = critical_segments(s, on, &son);
    const auto without = critical_segments(s, off, &soff);
    expect_same(with, without);
    EXPECT_EQ(soff.hidden_pairs, 0u);
    EXPECT_EQ(son.candidate_pairs, soff.candidate_pairs);
    // Measured: 2,082 of the 4,964 pairs (42%) and 38% of the wedges gone;
    // pinned at a quarter of the pairs, so that a cull that stops finding
    // hiders fails.
    EXPECT_GT(son.hidden_pairs, son.candidate_pairs / 4);
    EXPECT_LT(son.wedges, soff.wedges);
    std::printf("%zu faces: %llu of %llu pairs hidden, wedges %llu instead of %llu, %zu segments\n",
                s.faces.size(), (unsigned long long)son.hidden_pairs,
                (unsigned long long)son.candidate_pairs, (unsigned long long)son.wedges,
                (unsigned long long)soff.wedges, with.size());
  }
}

// With significance, the faces the power bound drops are left out a BVH
// node at a time (CriticalOptions::reach_culls, critical_culling.cpp): the
// oracle is the same pass looking at every face. The segments must be the
// same bit for bit, and so must the pairs counted in front and culled; a
// point light, which looks at every face, too. Measured on the 600-face
// office with a point light added, at T = 0.03 with 1 m elements: 3,281 of
// 5,561 pairs out of reach; pinned at a twentieth. A node's bound that is
// not one (its faces' largest area left out, a deliberate bug) drops faces
// whose own bound keeps them, and the segments change.
TEST(ReachCulls, LeaveOutWithoutChangingTheSegmentsOfAGeneratedOffice) {
  scene::Scene s = test::generated_office(600);
  s.point_lights.push_back({{4, 2.2, 3}, Rgb::all(5), "test light"});
  CriticalOptions on, off;
  on.significance = off.significance = 0.03;
  on.element_size = off.element_size = 1.0;
  off.reach_culls = false;
  CriticalStats son, soff;
  const auto with = critical_segments(s, on, &son);
  expect_same(with, critical_segments(s, off, &soff));
  EXPECT_EQ(son.candidate_pairs, soff.candidate_pairs);
  EXPECT_EQ(son.culled_pairs, soff.culled_pairs);
  EXPECT_EQ(soff.out_of_reach_pairs, 0u);
  EXPECT_GE(son.power_culled_pairs + son.out_of_reach_pairs, soff.power_culled_pairs);
  std::printf("%zu faces: %llu of %llu pairs out of reach, %zu segments\n", s.faces.size(),
              (unsigned long long)son.out_of_reach_pairs, (unsigned long long)son.candidate_pairs,
              with.size());
  EXPECT_GT(son.out_of_reach_pairs, son.candidate_pairs / 20);
}

// A box lit from inside by a lamp, and a block outside it: the block throws
// no shadow of the lamp, so it must be dropped; a block inside it must not.
TEST(HiddenOccluders, ABlockBehindAWallIsDroppedAndOneInFrontIsKept) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, 0.4, 0.6, 0.4, 0.6, 0.99, false, lamp);
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, grey, 1);                 // the room
  test::add_box(s, {0.3, 0.3, 0.1}, {0.5, 0.5, 0.3}, false, grey, 2);    // inside
  test::add_box(s, {0.3, 0.3, -0.6}, {0.5, 0.5, -0.4}, false, grey, 3);  // under the floor
  CriticalOptions on, off;
  off.hidden_culls = false;
  CriticalStats son, soff;
  expect_same(critical_segments(s, on, &son), critical_segments(s, off, &soff));
  // The block under the floor: its 6 faces lie in front of the lamp's
  // plane, and the floor hides each of them from the whole lamp.
  EXPECT_EQ(son.hidden_pairs, 6u);
}

// A screen with a slot between the lamp and a block: the crossings of the
// lines from the lamp's corners to the block's corners all fall on the
// screen, on both sides of the slot, but the lamp shines through the slot
// onto the block, whose shadow on the floor must stay.
TEST(HiddenOccluders, ABlockSeenThroughASlotIsKept) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(10));
  test::add_rect_z(s, 0.9, 1.1, 0.85, 1.05, 2, false, lamp);
  test::add_face(s, {{0, 0, 1}, {0.95, 0, 1}, {0.95, 1.2, 1}, {1.05, 1.2, 1}, {1.05, 0, 1}, {2, 0, 1},
                     {2, 2, 1}, {0, 2, 1}},
                 grey, 1);
  test::add_box(s, {0.8, 0.8, 0.3}, {1.2, 1.0, 0.5}, false, grey, 2);
  test::add_rect_z(s, -1, 3, -1, 3, 0, true, grey, 3);
  CriticalOptions on, off;
  off.hidden_culls = false;
  CriticalStats son, soff;
  const auto with = critical_segments(s, on, &son);
  expect_same(with, critical_segments(s, off, &soff));
  // Measured: two of the block's faces lie wholly behind the screen beside
  // the slot and go; the others stay.
  EXPECT_LT(son.hidden_pairs, 6u);
  std::size_t from_block = 0;
  for (const auto& c : with) from_block += c.occluder >= 2 && c.occluder <= 7;
  EXPECT_GT(from_block, 0u);  // the block's shadow through the slot
}

}  // namespace
}  // namespace penumbra::discontinuity
