#include "pipeline/gather_cache.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <unordered_map>

#include "util/progress.h"
#include "util/union_find.h"

namespace penumbra::pipeline {

namespace {

// A lattice cell of one face.
struct Cell {
  int face;
  std::int64_t ix, iy;
  bool operator==(const Cell& o) const { return face == o.face && ix == o.ix && iy == o.iy; }
  bool operator<(const Cell& o) const {
    if (face != o.face) return face < o.face;
    if (ix != o.ix) return ix < o.ix;
    return iy < o.iy;
  }
};
struct CellHash {
  std::size_t operator()(const Cell& c) const {
    std::uint64_t h = std::uint64_t(c.face) * 0x9E3779B97F4A7C15ull;
    h ^= std::uint64_t(c.ix) + 0x632BE59BD9B4E019ull + (h << 6) + (h >> 2);
    h ^= std::uint64_t(c.iy) + 0x85EBCA77C2B2AE63ull + (h << 6) + (h >> 2);
    return std::size_t(h);
  }
};

Cell cell_of(int face, const Vec2& q, double side) {
  return {face, std::int64_t(std::floor(q.x / side)), std::int64_t(std::floor(q.y / side))};
}

struct Record {
  int point;
  Vec2 q;
  double radius;
  Rgb value;
};

// Places in nested grids of sides spacing / 4^l, l = 0 .. kLevels - 1:
// what is looked up within a distance r is found in the 3 x 3 cells about
// the place at the finest level whose side is still at least r.
constexpr int kLevels = 12;
class NestedGrid {
 public:
  explicit NestedGrid(double spacing) {
    for (int l = 0; l < kLevels; ++l) side[std::size_t(l)] = spacing / std::pow(4.0, l);
  }
  // The finest level whose side is at least r (the coarsest for r above
  // the spacing, the finest for r near zero).
  double side_of(int level) const { return side[std::size_t(level)]; }
  int level_of(double r) const {
    int l = 0;
    while (l + 1 < kLevels && side[std::size_t(l + 1)] >= r) ++l;
    return l;
  }
  void insert(int level, int region, const Vec2& q, int item) {
    cells[std::size_t(level)][cell_of(region, q, side[std::size_t(level)])].push_back(item);
  }
  // Calls f(item) for the items of the 3 x 3 cells about q at `level`.
  template <class F>
  void around(int level, int region, const Vec2& q, F&& f) const {
    const auto& map = cells[std::size_t(level)];
    if (map.empty()) return;
    const Cell c = cell_of(region, q, side[std::size_t(level)]);
    for (std::int64_t dx = -1; dx <= 1; ++dx)
      for (std::int64_t dy = -1; dy <= 1; ++dy) {
        const auto it = map.find(Cell{region, c.ix + dx, c.iy + dy});
        if (it == map.end()) continue;
        for (int item : it->second) f(item);
      }
  }

 private:
  std::array<double, kLevels> side{};
  std::array<std::unordered_map<Cell, std::vector<int>, CellHash>, kLevels> cells;
};

// The records, found by what their reach holds.
class RecordGrid {
 public:
  RecordGrid(const std::vector<Record>& records, const std::vector<int>& region, double spacing)
      : records(records), region(region), by_reach(spacing) {}
  // Records [first, records.size()) join. A record is filed by its reach
  // when it joins; a reach that shrinks later is read as it is then.
  void add(std::size_t first) {
    for (std::size_t r = first; r < records.size(); ++r) {
      const Record& rec = records[r];
      by_reach.insert(by_reach.level_of(rec.radius), region[std::size_t(rec.point)], rec.q, int(r));
    }
  }
  // Calls f(record, distance) for every record of `region` whose reach
  // holds q (distance below its radius), in the order of the records.
  template <class F>
  void covering(int region_of_q, const Vec2& q, F&& f) const {
    std::vector<std::pair<int, double>> found;
    for (int l = 0; l < kLevels; ++l)
      by_reach.around(l, region_of_q, q, [&](int r) {
        const double d = length(records[std::size_t(r)].q - q);
        if (d < records[std::size_t(r)].radius) found.push_back({r, d});
      });
    std::sort(found.begin(), found.end());
    for (const auto& [r, d] : found) f(records[std::size_t(r)], d);
  }

 private:
  const std::vector<Record>& records;
  const std::vector<int>& region;
  NestedGrid by_reach;
};

// Whether two records disagree by more than their reach allows: within a
// record's reach the light changes by about `accuracy` of itself, so two
// records closer than the larger reach that differ by more than twice that
// (and by more than `floor`, a thousandth of the records' mean, so that two
// dark points do not) stand on either side of a change no distance saw.
bool disagree(const Rgb& a, const Rgb& b, double accuracy, double floor) {
  const double sa = a[0] + a[1] + a[2], sb = b[0] + b[1] + b[2];
  const double d = std::abs(sa - sb);
  return d > 2 * accuracy * std::max(std::abs(sa), std::abs(sb)) && d > floor;
}

// The moving least-squares value at q of the records that cover it
// (gather_cache.h), and whether they span the plane around q.
struct Fit {
  bool spans = false;  // a record at q, or three or more around it not on a line
  Rgb value;
};
Fit interpolate(const RecordGrid& grid, int region, const Vec2& q) {
  double w_sum = 0, r_sum = 0;
  Vec2 m{0, 0};
  Rgb y_mean, lo = Rgb::all(std::numeric_limits<double>::infinity()),
              hi = Rgb::all(-std::numeric_limits<double>::infinity());
  std::array<Vec2, 3> dy{};  // per channel: sum w d y
  double sxx = 0, sxy = 0, syy = 0;
  int count = 0;
  bool exact = false;
  Rgb exact_value;
  grid.covering(region, q, [&](const Record& rec, double d) {
    if (exact) return;
    if (d == 0) {
      exact = true;
      exact_value = rec.value;
      return;
    }
    const double w = rec.radius / d - 1;
    const Vec2 off = rec.q - q;
    w_sum += w;
    r_sum += w * rec.radius;
    m = m + off * w;
    sxx += w * off.x * off.x;
    sxy += w * off.x * off.y;
    syy += w * off.y * off.y;
    for (int c = 0; c < 3; ++c) {
      y_mean[c] += w * rec.value[c];
      dy[std::size_t(c)] = dy[std::size_t(c)] + off * (w * rec.value[c]);
      lo[c] = std::min(lo[c], rec.value[c]);
      hi[c] = std::max(hi[c], rec.value[c]);
    }
    ++count;
  });
  if (exact) return {true, exact_value};
  if (!(w_sum > 0)) return {false, Rgb::all(-1)};
  m = m * (1 / w_sum);
  y_mean = y_mean * (1 / w_sum);
  // The weighted covariance of the offsets: the records span the plane
  // when its smaller eigenvalue is at least (kSpan r)^2, r their weighted
  // mean radius; then the plane y = c + g . off through them gives c at q.
  constexpr double kSpan = 0.05;
  const double cxx = sxx / w_sum - m.x * m.x, cxy = sxy / w_sum - m.x * m.y,
               cyy = syy / w_sum - m.y * m.y;
  const double half_trace = 0.5 * (cxx + cyy);
  const double root = std::sqrt(std::max(0.0, half_trace * half_trace - (cxx * cyy - cxy * cxy)));
  const double smaller = half_trace - root;
  const double r = r_sum / w_sum;
  if (count < 3 || !(smaller >= kSpan * kSpan * r * r)) return {false, y_mean};
  const double det = cxx * cyy - cxy * cxy;
  Rgb out;
  for (int c = 0; c < 3; ++c) {
    // Covariance of the offsets with the values.
    const Vec2 cov = dy[std::size_t(c)] * (1 / w_sum) - m * y_mean[c];
    const Vec2 g{(cyy * cov.x - cxy * cov.y) / det, (cxx * cov.y - cxy * cov.x) / det};
    // Past the records' range by at most their spread: a plane may lead
    // out of the range at a point off their middle, not far out of it.
    const double spread = hi[c] - lo[c];
    out[c] = std::clamp(y_mean[c] - dot(g, m), lo[c] - spread, hi[c] + spread);
  }
  return {true, out};
}

}  // namespace

std::vector<int> smooth_regions(const mesh::Mesh& mesh) {
  const std::size_t n = mesh.elements.size();
  UnionFind sets(n);
  // Elements joined across every inner edge that is not a discontinuity of
  // the value: an edge's two elements meet with its vertices reversed.
  std::unordered_map<std::uint64_t, std::size_t> open;
  open.reserve(2 * n);
  for (std::size_t e = 0; e < n; ++e) {
    const mesh::Element& el = mesh.elements[e];
    for (int k = 0; k < 3; ++k) {
      const std::int8_t degree = el.edge_degree[std::size_t(k)];
      if (degree == 0 || degree == mesh::kBoundary) continue;
      const auto a = std::uint64_t(std::uint32_t(el.v[std::size_t(k)]));
      const auto b = std::uint64_t(std::uint32_t(el.v[std::size_t((k + 1) % 3)]));
      const auto it = open.find((b << 32) | a);
      if (it != open.end()) {
        sets.unite(e, it->second);
        open.erase(it);
      } else {
        open.emplace((a << 32) | b, e);
      }
    }
  }
  std::vector<int> region(n);
  for (std::size_t e = 0; e < n; ++e) region[e] = int(sets.find(e));
  return region;
}

std::vector<Rgb> cached_gather(const scene::Scene& scene, const std::vector<Vec3>& x,
                               const std::vector<int>& face, const std::vector<int>& region,
                               const GatherCacheOptions& options,
                               const std::function<GatheredPoint(int)>& gather_at,
                               GatherCacheStats& stats, Progress* progress) {
  const double spacing = options.spacing;
  const int n = int(x.size());
  std::vector<Vec2> q(static_cast<std::size_t>(n), Vec2{0, 0});
  tbb::parallel_for(0, n, [&](int i) {
    q[std::size_t(i)] = scene.faces[std::size_t(face[std::size_t(i)])].frame.to_local(x[std::size_t(i)]);
  });
  std::vector<Record> records;
  std::vector<char> gathered(static_cast<std::size_t>(n), 0);
  std::vector<int> pending(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) pending[std::size_t(i)] = i;
  stats = {};
  std::size_t resolved = 0;
  double value_sum = 0;
  RecordGrid grid(records, region, spacing);
  std::vector<int> record_of(static_cast<std::size_t>(n), -1);
  // The points by place, at the coarsest level and at kPointLevel, for
  // those a shrinking record may leave.
  constexpr int kPointLevel = 3;
  NestedGrid points(spacing);
  for (int i = 0; i < n; ++i)
    for (const int l : {0, kPointLevel}) points.insert(l, region[std::size_t(i)], q[std::size_t(i)], i);
  // Past this many halvings every point left is gathered: the lattice's
  // cells are then far below any mesh's points' spacing.
  constexpr int kMaxLevels = 40;
  for (double side = spacing; !pending.empty(); side *= 0.5, ++stats.levels) {
    // The sites: per cell, the pending point nearest its centre (ties: the
    // lower index).
    struct Candidate {
      Cell cell;
      double d2;
      int point;
      bool operator<(const Candidate& o) const {
        if (!(cell == o.cell)) return cell < o.cell;
        if (d2 != o.d2) return d2 < o.d2;
        return point < o.point;
      }
    };
    std::vector<int> sites;
    if (stats.levels >= kMaxLevels) {
      sites = pending;
    } else {
      std::vector<Candidate> candidates(pending.size());
      tbb::parallel_for(std::size_t(0), pending.size(), [&](std::size_t k) {
        const int i = pending[k];
        const Cell c = cell_of(region[std::size_t(i)], q[std::size_t(i)], side);
        const Vec2 centre{(double(c.ix) + 0.5) * side, (double(c.iy) + 0.5) * side};
        const Vec2 off = q[std::size_t(i)] - centre;
        candidates[k] = {c, dot(off, off), i};
      });
      std::sort(candidates.begin(), candidates.end());
      for (std::size_t k = 0; k < candidates.size(); ++k)
        if (k == 0 || !(candidates[k].cell == candidates[k - 1].cell))
          sites.push_back(candidates[k].point);
      std::sort(sites.begin(), sites.end());
    }
    const std::size_t first = records.size();
    records.resize(first + sites.size());
    tbb::parallel_for(std::size_t(0), sites.size(), [&](std::size_t k) {
      const int i = sites[k];
      const GatheredPoint g = gather_at(i);
      const double distance = g.distance >= 0 ? g.distance : 0;  // NaN: none
      const double reach =
          std::clamp(options.accuracy * distance, options.smallest_reach, spacing);
      records[first + k] = {i, q[std::size_t(i)], reach, g.value};
      gathered[std::size_t(i)] = 1;
      record_of[std::size_t(i)] = int(first + k);
    });
    stats.gathers += sites.size();
    for (std::size_t r = first; r < records.size(); ++r)
      value_sum += records[r].value[0] + records[r].value[1] + records[r].value[2];
    const double floor = 1e-3 * value_sum / double(records.size());
    grid.add(first);
    // Each new record against the records near it (either reaching the
    // other): a pair that disagrees keeps each other out of reach (each
    // radius at most half their distance), so the next lattice puts a site
    // between them.
    std::vector<std::vector<std::pair<int, double>>> shrink(sites.size());
    tbb::parallel_for(first, records.size(), [&](std::size_t r) {
      const Record& rec = records[r];
      const int g = region[std::size_t(rec.point)];
      auto check = [&](int o, double d) {
        if (std::size_t(o) != r && disagree(rec.value, records[std::size_t(o)].value,
                                            options.accuracy, floor))
          shrink[r - first].push_back({o, d});
      };
      grid.covering(g, rec.q, [&](const Record& other, double d) {
        check(int(&other - records.data()), d);
      });
      // The records within its own reach that do not reach it.
      const int level = rec.radius <= points.side_of(kPointLevel) ? kPointLevel : 0;
      points.around(level, g, rec.q, [&](int i) {
        const int o = record_of[std::size_t(i)];
        if (o < 0) return;
        const double d = length(q[std::size_t(i)] - rec.q);
        if (d < rec.radius && !(d < records[std::size_t(o)].radius)) check(o, d);
      });
    });
    std::vector<double> radius(records.size());
    for (std::size_t r = 0; r < records.size(); ++r) radius[r] = records[r].radius;
    for (std::size_t k = 0; k < shrink.size(); ++k)
      for (const auto& [o, d] : shrink[k]) {
        radius[first + k] = std::min(radius[first + k], 0.5 * d);
        radius[std::size_t(o)] = std::min(radius[std::size_t(o)], 0.5 * d);
      }
    // The points to look at again: those no record covered, and those in
    // the old reach of a record that shrank.
    std::vector<int> again = pending;
    for (std::size_t r = 0; r < records.size(); ++r) {
      if (!(radius[r] < records[r].radius)) continue;
      const Record& rec = records[r];
      const int g = region[std::size_t(rec.point)];
      const int level = rec.radius <= points.side_of(kPointLevel) ? kPointLevel : 0;
      points.around(level, g, rec.q, [&](int i) {
        if (!gathered[std::size_t(i)] && length(q[std::size_t(i)] - rec.q) < rec.radius)
          again.push_back(i);
      });
      records[r].radius = radius[r];
    }
    std::sort(again.begin(), again.end());
    again.erase(std::unique(again.begin(), again.end()), again.end());
    std::vector<char> spans(again.size(), 0);
    tbb::parallel_for(std::size_t(0), again.size(), [&](std::size_t k) {
      const int i = again[k];
      spans[k] = gathered[std::size_t(i)] ||
                 interpolate(grid, region[std::size_t(i)], q[std::size_t(i)]).spans;
    });
    pending.clear();
    for (std::size_t k = 0; k < again.size(); ++k)
      if (!spans[k]) pending.push_back(again[k]);
    const std::size_t now = std::size_t(n) - pending.size();
    if (progress && now > resolved) progress->advance(now - resolved);
    resolved = std::max(resolved, now);
  }
  // Every point from every record, once all are known.
  std::vector<Rgb> out(static_cast<std::size_t>(n));
  std::vector<Rgb> own(static_cast<std::size_t>(n));
  for (const Record& rec : records) own[std::size_t(rec.point)] = rec.value;
  tbb::parallel_for(0, n, [&](int i) {
    out[std::size_t(i)] = gathered[std::size_t(i)]
                              ? own[std::size_t(i)]
                              : interpolate(grid, region[std::size_t(i)], q[std::size_t(i)]).value;
  });
  return out;
}

}  // namespace penumbra::pipeline
