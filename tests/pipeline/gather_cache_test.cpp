// The gather cache of two passes (pipeline/gather_cache.h) against closed
// forms: gathers whose value and distance are known functions of the point,
// on a grid of points over a unit square, so that what it must give at every
// point is known exactly.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <vector>

#include "mesh/mesh.h"
#include "pipeline/gather_cache.h"
#include "support/scenes.h"

namespace penumbra::pipeline {
namespace {

// k x k points on the unit square z = 0 (face 0), off the lattices' lines.
struct Points {
  std::vector<Vec3> x;
  std::vector<int> face, region;
};
Points grid(int k) {
  Points p;
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j) {
      p.x.push_back({(i + 0.37) / k, (j + 0.61) / k, 0});
      p.face.push_back(0);
      p.region.push_back(0);
    }
  return p;
}

using Light = std::function<GatheredPoint(const Vec3&)>;

GatherCacheOptions options(double accuracy, double spacing) {
  GatherCacheOptions o;
  o.accuracy = accuracy;
  o.spacing = spacing;
  return o;
}

// A step from 1 to 3 at x = 0.5 that no distance sees (every gather 1 m
// from what it sees).
GatheredPoint unseen_step(const Vec3& x) { return {Rgb::all(x.x < 0.5 ? 1.0 : 3.0), 1.0}; }

std::vector<Rgb> run(const Points& p, const Light& light, const GatherCacheOptions& o,
                     GatherCacheStats& stats) {
  const scene::Scene s = test::unit_square();
  std::atomic<int> calls{0};
  const auto at = [&](int i) {
    calls.fetch_add(1);
    return light(p.x[std::size_t(i)]);
  };
  std::vector<Rgb> out = cached_gather(s, p.x, p.face, p.region, o, at, stats);
  EXPECT_EQ(std::size_t(calls.load()), stats.gathers);  // each record one gather
  return out;
}

// Light that changes linearly over the face, seen from 1 m: a record
// reaches 0.1 m at accuracy 0.1, and the plane fitted through the records
// around a point is the light itself. Measured: 341 gathers for 3,600
// points (a point is covered once three records around it span the
// plane), every value within 6e-15 of the closed form; the records'
// weighted mean instead of the plane (a deliberate bug) is off by up to
// 15%. Pinned at 1e-12 relative (rounding of a 3 x 3 fit), with fewer
// than a fifth of the points gathered.
TEST(GatherCache, LightThatChangesLinearlyIsInterpolatedExactly) {
  const Points p = grid(60);
  const GatherCacheOptions o = options(0.1, 1);
  const Light light = [](const Vec3& x) {
    return GatheredPoint{Rgb{1 + 2 * x.x + 3 * x.y, 2 - x.x, 0.5 + x.y}, 1.0};
  };
  GatherCacheStats stats;
  const std::vector<Rgb> out = run(p, light, o, stats);
  double worst = 0;
  for (std::size_t i = 0; i < out.size(); ++i) {
    const Rgb want = light(p.x[i]).value;
    for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(out[i][c] - want[c]) / want[c]);
  }
  std::printf("linear light: %zu gathers for %zu points, %d lattices, worst relative %.3g\n",
              stats.gathers, out.size(), stats.levels, worst);
  EXPECT_LT(worst, 1e-12);
  EXPECT_LT(stats.gathers, out.size() / 5);
}

// A step of 10% at x = 0.5 whose distance the gathers see (each point's
// distance is its distance to the step, as a point's clearance is to a
// wall): a record never reaches across it, so every point takes the light
// of its own side exactly. The step is smaller than two records must
// differ by to be kept apart (twice the accuracy), so it is the distance
// alone that holds them: with every record reaching the whole lattice (a
// deliberate bug: the distance ignored), points next to the step take a
// blend of both sides.
TEST(GatherCache, NoRecordReachesAcrossAStepItsDistanceSees) {
  const Points p = grid(60);
  const GatherCacheOptions o = options(0.2, 1);
  const Light light = [](const Vec3& x) {
    return GatheredPoint{Rgb::all(x.x < 0.5 ? 1.0 : 1.1), std::abs(x.x - 0.5)};
  };
  GatherCacheStats stats;
  const std::vector<Rgb> out = run(p, light, o, stats);
  for (std::size_t i = 0; i < out.size(); ++i)
    ASSERT_EQ(out[i], light(p.x[i]).value) << "at " << p.x[i];
  std::printf("step seen: %zu gathers for %zu points\n", stats.gathers, out.size());
}

// The same step unseen (distance 1 everywhere) but a region boundary
// along it, as a contact curve divides a face: records stay on their side.
TEST(GatherCache, RecordsStayInTheirRegion) {
  Points p = grid(60);
  for (std::size_t i = 0; i < p.x.size(); ++i) p.region[i] = p.x[i].x < 0.5 ? 0 : 1;
  const GatherCacheOptions o = options(0.1, 1);
  const Light light = unseen_step;
  GatherCacheStats stats;
  const std::vector<Rgb> out = run(p, light, o, stats);
  for (std::size_t i = 0; i < out.size(); ++i)
    ASSERT_EQ(out[i], light(p.x[i]).value) << "at " << p.x[i];
}

// The step neither seen nor bounded: records that disagree keep each
// other out of reach, so the lattices close in on it and only the points
// next to it could take a value between the two sides. Measured: no point
// is off at all (702 gathers); pinned at none more than 1.5 grid spacings
// from the step. Without the disagreement (a deliberate bug), records
// reaching 0.1 m blend the two sides 5.4 spacings away.
TEST(GatherCache, RecordsThatDisagreeCloseInOnAStepNoDistanceSees) {
  const int k = 60;
  const Points p = grid(k);
  const GatherCacheOptions o = options(0.1, 1);
  const Light light = unseen_step;
  GatherCacheStats stats;
  const std::vector<Rgb> out = run(p, light, o, stats);
  double farthest = 0;
  for (std::size_t i = 0; i < out.size(); ++i)
    if (!(out[i] == light(p.x[i]).value))
      farthest = std::max(farthest, std::abs(p.x[i].x - 0.5) * k);
  std::printf("step unseen: %zu gathers, farthest point off %.2f spacings from it\n",
              stats.gathers, farthest);
  EXPECT_LE(farthest, 1.5);
}

// Which points are gathered depends on the points alone: the same values,
// bit for bit, with one thread or several.
TEST(GatherCache, SameForAnyThreadCount) {
  const Points p = grid(50);
  const GatherCacheOptions o = options(0.15, 0.5);
  const Light light = [](const Vec3& x) {
    return GatheredPoint{Rgb{std::sin(7 * x.x) + 2, std::cos(5 * x.y) + 2, x.x * x.y + 1},
                         0.05 + x.x};
  };
  GatherCacheStats many_stats, one_stats;
  const std::vector<Rgb> many = run(p, light, o, many_stats);
  std::vector<Rgb> one;
  {
    tbb::global_control one_thread(tbb::global_control::max_allowed_parallelism, 1);
    one = run(p, light, o, one_stats);
  }
  EXPECT_EQ(many_stats.gathers, one_stats.gathers);
  ASSERT_EQ(many.size(), one.size());
  for (std::size_t i = 0; i < one.size(); ++i) EXPECT_EQ(many[i], one[i]);
}

// smooth_regions: a contact (degree 0) across the square parts it in two,
// a penumbra line (degree 2) does not.
TEST(GatherCache, AContactCurvePartsAFaceAndAPenumbraLineDoesNot) {
  const scene::Scene s = test::unit_square();
  for (const int degree : {0, 2}) {
    const auto cut = test::segment(s, {0.5, 0, 0}, {0.5, 1, 0}, degree);
    const mesh::Mesh m = mesh::discontinuity_mesh(s, {cut}, 0.25);
    const std::vector<int> region = smooth_regions(m);
    int left = -1, right = -1;
    bool one_each = true;
    for (std::size_t e = 0; e < m.elements.size(); ++e) {
      int& side = m.elements[e].centroid.x < 0.5 ? left : right;
      if (side < 0) side = region[e];
      one_each = one_each && side == region[e];
    }
    EXPECT_TRUE(one_each) << "degree " << degree;
    if (degree == 0)
      EXPECT_NE(left, right);
    else
      EXPECT_EQ(left, right);
  }
}

}  // namespace
}  // namespace penumbra::pipeline
