// What the significance test (discontinuity/significance.h,
// docs/significance.md) promises, checked against the exact direct light:
// for every (emitter, occluder) pair it drops at threshold T, that occluder
// changes the emitter's direct irradiance at no point by T times the
// emitter's peak or more. The change is measured by back-projection
// (transport::ExactDirect) with the occluder in place and moved far out of
// the scene, at grids of points on every face.
//
// A scene where the bound matters: each occluder has a receiving plate 2 cm
// behind it, right under the light, so its shadow there takes away nearly
// all that the bound allows (A / (pi h^2), A the light's area, h the
// occluder's distance below the light's plane). With a bound 20 times too
// small, occluders whose shadows take away 1.15 to 4.4 times T times the
// peak would be dropped.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "discontinuity/critical.h"
#include "discontinuity/significance.h"
#include "geometry/lambert.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"

namespace penumbra::transport {
namespace {

constexpr double kExitance = 10;

// A 0.2 m square light 2 m above a 4 m floor, facing down; a shelf beside
// and below the light (its nearest point sees the light at close range and
// sets the light's peak); a 0.1 m square occluder at height z under the
// light, facing down, with a 0.3 m plate facing up 2 cm below it.
struct Stack {
  scene::Scene s;
  int light = -1, occluder = -1, plate = -1;
  explicit Stack(double z) {
    const int grey = test::add_material(s, "grey", Rgb::all(0.5));
    const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(kExitance));
    test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey, 0);  // floor
    light = test::add_rect_z(s, -0.1, 0.1, -0.1, 0.1, 2, false, lamp, 1);
    test::add_rect_z(s, 0.3, 0.6, -0.15, 0.15, 1.5, true, grey, 2);  // shelf
    occluder = test::add_rect_z(s, -0.05, 0.05, -0.05, 0.05, z, false, grey, 3);
    plate = test::add_rect_z(s, -0.15, 0.15, -0.15, 0.15, z - 0.02, true, grey, 4);
  }
};

// Points of an axis-aligned rectangle in a z plane, 1e-4 inside its edges:
// a 21 x 21 grid over it and one over its part under the light's
// surroundings, [-0.4, 0.4]^2, where the shadows fall (the centre among
// both), and the point nearest p.
std::vector<Vec3> points_of(const scene::Face& f, const Vec3& p) {
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const Vec3& v : f.vertices) {
    x0 = std::min(x0, v.x), x1 = std::max(x1, v.x);
    y0 = std::min(y0, v.y), y1 = std::max(y1, v.y);
  }
  const double z = f.vertices[0].z, e = 1e-4;
  std::vector<Vec3> out;
  auto grid = [&](double a0, double a1, double b0, double b1) {
    if (!(a0 < a1 && b0 < b1)) return;
    for (int i = 0; i <= 20; ++i)
      for (int j = 0; j <= 20; ++j)
        out.push_back(
            {a0 + e + (a1 - a0 - 2 * e) * i / 20, b0 + e + (b1 - b0 - 2 * e) * j / 20, z});
  };
  grid(x0, x1, y0, y1);
  grid(std::max(x0, -0.4), std::min(x1, 0.4), std::max(y0, -0.4), std::min(y1, 0.4));
  out.push_back({std::clamp(p.x, x0 + e, x1 - e), std::clamp(p.y, y0 + e, y1 - e), z});
  return out;
}

TEST(Significance, ADroppedOccluderChangesTheExactLightByLessThanTheThreshold) {
  const double threshold = 0.2;
  int dropped_everywhere = 0, dropped_occluders = 0;
  double closest = 0;  // the largest change of a dropped pair, over T times the peak
  for (double z : {0.3, 0.6, 1.0, 1.3}) {
    SCOPED_TRACE(z);
    const Stack st(z);
    const scene::Scene& s = st.s;
    discontinuity::CriticalOptions cut_options;
    cut_options.significance = threshold;
    const auto all = discontinuity::critical_segments(s, {});
    const auto cut = discontinuity::critical_segments(s, cut_options);
    auto from = [](const std::vector<discontinuity::CriticalSegment>& v, int f) {
      return std::count_if(v.begin(), v.end(), [&](const discontinuity::CriticalSegment& c) {
        return c.occluder == f;
      });
    };
    // The light's peak: the largest unoccluded irradiance over the sample
    // points (each face's grid and its point nearest the light's centre,
    // where the reference of docs/significance.md is taken), by Lambert's
    // closed form.
    const Vec3 centre{0, 0, 2};
    double peak = 0;
    std::vector<std::vector<Vec3>> points(s.faces.size());
    for (std::size_t f = 0; f < s.faces.size(); ++f) {
      if (int(f) == st.light) continue;
      points[f] = points_of(s.faces[f], centre);
      for (const Vec3& p : points[f])
        peak = std::max(peak, kExitance * point_polygon_form_factor(p, s.faces[f].normal,
                                                                    s.faces[st.light].vertices));
    }
    ASSERT_GT(peak, 0);
    const ExactDirect with(s);
    for (std::size_t o = 0; o < s.faces.size(); ++o) {
      if (int(o) == st.light || from(all, int(o)) == 0 || from(cut, int(o)) > 0) continue;
      // Dropped: every curve it casts at T = 0 is gone at T.
      ++dropped_everywhere;
      dropped_occluders += int(o) == st.occluder;
      scene::Scene moved = s;
      for (Vec3& v : moved.faces[o].vertices) v.x += 100;  // far out of every shaft
      scene::finish_face(moved.faces[o]);
      const ExactDirect without(moved);
      double change = 0;
      for (std::size_t f = 0; f < s.faces.size(); ++f) {
        if (f == o) continue;
        for (const Vec3& p : points[f]) {
          const double a = with.irradiance(p, s.faces[f].normal, int(f))[0];
          const double b = without.irradiance(p, s.faces[f].normal, int(f))[0];
          change = std::max(change, std::abs(a - b));
        }
      }
      std::printf("z %.1f: face %zu dropped, changes the light by %.3g of T times the peak %.4g\n",
                  z, o, change / (threshold * peak), peak);
      closest = std::max(closest, change / (threshold * peak));
      // The promise, with the peak over the sample points (a lower bound on
      // the true peak, so this is at least as strict). The exact light is
      // exact to rounding (1e-12 of it): no tolerance.
      EXPECT_LT(change, threshold * peak) << "face " << o << " (occluder " << st.occluder << ")";
    }
  }
  // The lowest occluder and plates are dropped (their bound is below T
  // times the shelf's peak), the higher ones kept; and a dropped occluder's
  // shadow comes close to what the bound allows (the test would see a
  // bound a few times too small).
  EXPECT_GE(dropped_occluders, 1);
  EXPECT_LE(dropped_occluders, 2);
  EXPECT_GT(closest, 0.5);
  std::printf("%d pairs dropped; the closest took away %.2f of T times the peak\n",
              dropped_everywhere, closest);
}

// The power bound (docs/significance.md, "What a shadow holds"): with an
// element size h, a pair is also dropped when the light its shadow can keep
// from every receiver together is below T times what an h x h patch gets at
// the emitter's peak. Checked against the shadow itself: the exact direct
// light with and without the occluder, their difference integrated over the
// floor by the midpoint rule on 6.7 mm cells (the difference is continuous,
// a penumbra's, so the rule's error is far below the 2% margin between the
// bound and the largest shadow dropped). Square occluders of three sizes at
// three heights under the light, one at a time, facing it; the floor
// catches everything that passes them. The peak bound alone drops none of
// them (a receiver right behind an occluder is in its umbra however small
// it is), so every drop here is the power bound's.
TEST(Significance, ADroppedShadowHoldsLessLightThanTheThresholdOfAnElement) {
  const double threshold = 0.05, h = 0.25;
  int dropped = 0, kept = 0;
  double closest = 0;  // the largest shadow dropped, over T times the peak times h^2
  for (double side : {0.02, 0.05, 0.1}) {
    for (double z : {0.5, 1.0, 1.3}) {
      SCOPED_TRACE(testing::Message() << "side " << side << ", z " << z);
      scene::Scene s;
      const int grey = test::add_material(s, "grey", Rgb::all(0.5));
      const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(kExitance));
      const int floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey, 0);
      const int light = test::add_rect_z(s, -0.1, 0.1, -0.1, 0.1, 2, false, lamp, 1);
      test::add_rect_z(s, 0.3, 0.6, -0.15, 0.15, 1.5, true, grey, 2);  // shelf: sets the peak
      const double a = side / 2;
      const int occluder = test::add_rect_z(s, -a, a, -a, a, z, false, grey, 3);
      discontinuity::CriticalOptions options;
      options.significance = threshold;
      options.element_size = h;
      discontinuity::CriticalStats stats;
      const auto cut = discontinuity::critical_segments(s, options, &stats);
      const bool gone = std::none_of(cut.begin(), cut.end(), [&](const discontinuity::CriticalSegment& c) {
        return c.occluder == occluder;
      });
      // The peak as the first test takes it (at each face's point nearest
      // the light's centre, the reference's own points; the shelf's edge).
      double peak = 0;
      for (std::size_t f = 0; f < s.faces.size(); ++f) {
        if (int(f) == light) continue;
        for (const Vec3& p : points_of(s.faces[f], {0, 0, 2}))
          peak = std::max(peak, kExitance * point_polygon_form_factor(p, s.faces[f].normal,
                                                                      s.faces[light].vertices));
      }
      scene::Scene moved = s;
      for (Vec3& v : moved.faces[std::size_t(occluder)].vertices) v.x += 100;
      scene::finish_face(moved.faces[std::size_t(occluder)]);
      const ExactDirect with(s), without(moved);
      // The shadow reaches at most a + (a + 0.1) z / (2 - z) <= 0.33 m from
      // the axis; the grid covers 0.4 m, and its rim must be unshadowed.
      const int n = 120;
      const double half = 0.4, cell = 2 * half / n;
      double power = 0, rim = 0;
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
          const Vec3 p{-half + (i + 0.5) * cell, -half + (j + 0.5) * cell, 0};
          const double d = without.irradiance(p, {0, 0, 1}, floor)[0] -
                           with.irradiance(p, {0, 0, 1}, floor)[0];
          power += d * cell * cell;
          if (i == 0 || j == 0 || i == n - 1 || j == n - 1) rim = std::max(rim, std::abs(d));
        }
      EXPECT_EQ(rim, 0);
      const double ratio = power / (threshold * peak * h * h);
      std::printf("side %.2f z %.1f: %s, its shadow holds %.3g of T times the peak times h^2\n",
                  side, z, gone ? "dropped" : "kept", ratio);
      if (gone) {
        ++dropped;
        closest = std::max(closest, ratio);
        EXPECT_LT(ratio, 1);  // the promise
      } else {
        ++kept;
      }
    }
  }
  // Some dropped, some kept, and a dropped shadow close to the bound (a
  // bound a few times too small would drop shadows over the threshold).
  EXPECT_GE(dropped, 3);
  EXPECT_GE(kept, 2);
  EXPECT_GT(closest, 0.5);
}

// The outline of a kept shadow (docs/significance.md): a thin box lying on
// the floor under a light, like a laptop in the sun. Its top is kept by the
// power bound, its four sides alone would be dropped (asserted from the
// bounds themselves), yet the box's vertical edges, each shared by two
// sides, bound the top's shadow: across the line from such an edge's foot
// the floor goes from the light's full share to nothing. So each vertical
// silhouette edge must cast its shadow line whole, from its foot to the
// projection of its top corner from the light (from an emitter vertex, for
// a polygon emitter), placed by construction (1e-9 m: the ends are
// computed in double precision from coordinates of order 1). With the
// sides dropped the lines are missing and the floor's elements straddle
// the shadow's corners. For a point light and for a 0.1 m square emitter
// at the same place.
TEST(Significance, AKeptFaceKeepsTheOutlineOfItsSolidsShadow) {
  const double threshold = 0.03, h = 1.0;
  const Vec3 light{0.5, 0.3, 1.0};
  for (const bool point : {true, false}) {
    SCOPED_TRACE(point ? "point light" : "polygon emitter");
    scene::Scene s;
    const int grey = test::add_material(s, "grey", Rgb::all(0.5));
    const int floor = test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey, 0);
    const Vec3 lo{-0.15, -0.1, 0}, hi{0.15, 0.1, 0.015};
    const int first_box_face = int(s.faces.size());
    test::add_box(s, lo, hi, false, grey, 1);
    int emitter = -1;
    if (point) {
      s.point_lights.push_back({light, Rgb::all(10), "test"});
    } else {
      const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(kExitance));
      emitter = test::add_rect_z(s, light.x - 0.05, light.x + 0.05, light.y - 0.05, light.y + 0.05,
                                 light.z, false, lamp, 2);
    }
    int top = -1;
    std::vector<int> sides;
    for (int f = first_box_face; f < first_box_face + 6; ++f) {
      const Vec3 n = s.faces[std::size_t(f)].normal;
      if (n.z > 0.5) top = f;
      if (std::abs(n.z) < 0.5) sides.push_back(f);
    }
    ASSERT_GE(top, 0);
    ASSERT_EQ(sides.size(), 4u);
    // The premise: the power bound keeps the top and would drop every
    // side, which the peak bound keeps.
    const double reference = point ? discontinuity::point_light_reference(s, light)
                                   : discontinuity::emitter_reference_factor(s, emitter);
    auto power = [&](int f) {
      return point ? discontinuity::point_light_power_bound(s, light, f)
                   : discontinuity::emitter_power_bound(s, emitter, f);
    };
    auto peak = [&](int f) {
      return point ? discontinuity::point_light_pair_bound(s, light, f)
                   : discontinuity::emitter_pair_bound(s, emitter, f);
    };
    EXPECT_GE(power(top), threshold * reference * h * h);
    for (const int f : sides) {
      EXPECT_LT(power(f), threshold * reference * h * h) << "side " << f;
      EXPECT_GE(peak(f), threshold * reference) << "side " << f;
    }
    discontinuity::CriticalOptions options;
    options.significance = threshold;
    options.element_size = h;
    discontinuity::CriticalStats stats;
    const auto segments = discontinuity::critical_segments(s, options, &stats);
    EXPECT_EQ(stats.outline_pairs, 4u);  // the four sides
    // The apexes: the light, or the emitter's vertices.
    std::vector<Vec3> apexes{light};
    if (!point) apexes = s.faces[std::size_t(emitter)].vertices;
    // The vertical edges the light sees on one side only (from (0.5, 0.3)
    // and all around it): at the corners (0.15, -0.1) and (-0.15, 0.1).
    const auto& fr = s.faces[std::size_t(floor)].frame;
    for (const Vec3 foot : {Vec3{0.15, -0.1, 0}, Vec3{-0.15, 0.1, 0}}) {
      const Vec3 tip = foot + Vec3{0, 0, hi.z};
      int hits = 0;
      for (const Vec3& v : apexes) {
        const Vec3 shadow = v + (tip - v) * (v.z / (v.z - tip.z));
        for (const auto& c : segments) {
          if (c.face != floor || c.kind != discontinuity::CurveKind::kEV) continue;
          const Vec3 a = fr.to_world(c.a), b = fr.to_world(c.b);
          hits += (length(a - foot) < 1e-9 && length(b - shadow) < 1e-9) ||
                  (length(b - foot) < 1e-9 && length(a - shadow) < 1e-9);
        }
      }
      // Every apex sees this edge as a silhouette: one line from each.
      EXPECT_EQ(hits, int(apexes.size())) << "shadow lines from the foot " << foot.x << ", " << foot.y;
    }
  }
}

// Without an element size the power bound is off: the pairs above are kept.
TEST(Significance, ThePowerBoundNeedsAnElementSize) {
  scene::Scene s;
  const int grey = test::add_material(s, "grey", Rgb::all(0.5));
  const int lamp = test::add_material(s, "lamp", Rgb::all(0), Rgb::all(kExitance));
  test::add_rect_z(s, -2, 2, -2, 2, 0, true, grey, 0);
  test::add_rect_z(s, -0.1, 0.1, -0.1, 0.1, 2, false, lamp, 1);
  test::add_rect_z(s, 0.3, 0.6, -0.15, 0.15, 1.5, true, grey, 2);
  test::add_rect_z(s, -0.01, 0.01, -0.01, 0.01, 1.0, false, grey, 3);
  discontinuity::CriticalOptions options;
  options.significance = 0.05;
  discontinuity::CriticalStats off, on;
  discontinuity::critical_segments(s, options, &off);
  options.element_size = 0.25;
  discontinuity::critical_segments(s, options, &on);
  EXPECT_EQ(off.culled_pairs, 0u);
  EXPECT_EQ(on.power_culled_pairs, 1u);
  EXPECT_EQ(on.culled_pairs, 1u);
}

}  // namespace
}  // namespace penumbra::transport
