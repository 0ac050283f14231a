// The lines of an EEE triple along the emitter edge (eee_internal.h,
// eee.cpp's file comment): the line of each t, the runs of t where the cheap
// conditions hold (a grid and bisection), the stretches of one receiver
// inside them, and the chords that follow each stretch's conic within the
// deviation bound. Whether a line is seen, and what it reaches, is
// eee_visibility.cpp's (TripleTracer::state).
#include <vector>

#include "discontinuity/eee_internal.h"

namespace penumbra::discontinuity::detail {
namespace {

// Where the line x = p + lambda d meets the line q0 + u (q1 - q0): false if
// they are parallel.
bool meet(const Vec3& p, const Vec3& d, const Vec3& q0, const Vec3& q1, double& lambda, double& u) {
  const Vec3 dq = q1 - q0, c = cross(d, dq), w = q0 - p;
  const double cc = dot(c, c);
  if (!(cc > 0)) return false;
  lambda = dot(cross(w, dq), c) / cc;
  u = dot(cross(w, d), c) / cc;
  return true;
}

}  // namespace

Line line_at(const Triple& tr, double t) {
  Line l;
  l.p = tr.e0 + (tr.e1 - tr.e0) * t;
  const Vec3 na = cross(tr.a->b - tr.a->a, tr.a->a - l.p);
  const Vec3 nb = cross(tr.b->b - tr.b->a, tr.b->a - l.p);
  l.d = cross(na, nb);
  // The planes coincide (p on both lines' common plane) or p is on a or b.
  if (!(length(l.d) > 1e-12 * length(na) * length(nb))) return l;
  l.d = normalize(l.d);
  if (!meet(l.p, l.d, tr.a->a, tr.a->b, l.la, l.ua)) return l;
  if (!meet(l.p, l.d, tr.b->a, tr.b->b, l.lb, l.ub)) return l;
  if (l.la < 0) {
    l.d = -l.d;
    l.la = -l.la;
    l.lb = -l.lb;
  }
  l.ok = true;
  return l;
}

std::vector<TripleTracer::Stretch> TripleTracer::run() {
  std::vector<Stretch> out;
  std::vector<Line> grid(kCheapSamples + 1);
  std::vector<char> cheap_ok(kCheapSamples + 1);
  for (int i = 0; i <= kCheapSamples; ++i) {
    grid[std::size_t(i)] = line_at(tr, at(i));
    cheap_ok[std::size_t(i)] = cheap(grid[std::size_t(i)]);
  }
  for (int i = 0; i <= kCheapSamples;) {
    if (!cheap_ok[std::size_t(i)]) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 <= kCheapSamples && cheap_ok[std::size_t(j + 1)]) ++j;
    // The run's ends: the last valid points next to the invalid samples.
    const double t0 = i == 0 ? 0.0 : bisect_cheap(at(i - 1), at(i));
    const double t1 = j == kCheapSamples ? 1.0 : bisect_cheap(at(j + 1), at(j));
    trace_run(t0, i, j, t1, grid, out);
    i = j + 1;
  }
  return out;
}

Vec3 TripleTracer::point(double t, int f) const {
  const Line l = line_at(tr, t);
  const scene::Face& face = scene.faces[std::size_t(f)];
  const double lambda = dot(face.frame.origin - l.p, face.normal) / dot(l.d, face.normal);
  return l.p + l.d * lambda;
}

bool TripleTracer::cheap(double t) const { return cheap(line_at(tr, t)); }

bool TripleTracer::cheap(const Line& l) const {
  if (!l.ok) return false;
  if (!(l.ua > 0 && l.ua < 1 && l.ub > 0 && l.ub < 1)) return false;
  if (!(l.la > 0 && l.lb > l.la)) return false;
  if (!(dot(l.d, emitter.normal) > 0)) return false;
  return is_silhouette(scene, *tr.a, l.p, tol.plane) && is_silhouette(scene, *tr.b, l.p, tol.plane);
}

double TripleTracer::bisect_cheap(double bad, double good) const {
  for (int k = 0; k < kBisections; ++k) {
    const double mid = 0.5 * (bad + good);
    if (mid == bad || mid == good) break;
    (cheap(mid) ? good : bad) = mid;
  }
  return good;
}

void TripleTracer::trace_run(double t0, int i, int j, double t1, const std::vector<Line>& grid,
                             std::vector<Stretch>& out) {
  std::vector<double> ts{t0};
  std::vector<int> states{state(line_at(tr, t0), true)};
  for (int k = i; k <= j; ++k)
    if (at(k) > t0 && at(k) < t1) {
      ts.push_back(at(k));
      states.push_back(state(grid[std::size_t(k)], true));
    }
  ts.push_back(t1);
  states.push_back(state(line_at(tr, t1), true));
  double start = ts[0], last = ts[0];  // last: the latest t known to be in `current`
  int current = states[0];
  std::size_t k = 1;
  while (k < ts.size()) {
    if (states[k] == current) {
      last = ts[k++];
      continue;
    }
    // A change between `last` and ts[k]: bisect to adjacent points, ending
    // the one stretch and starting the other. A third state met on the way
    // starts its stretch at the point found, and the search goes on from
    // there to ts[k].
    double lo = last, hi = ts[k];
    int s_hi = states[k];
    for (int n = 0; n < kBisections; ++n) {
      const double mid = 0.5 * (lo + hi);
      if (mid == lo || mid == hi) break;
      const int s = state(mid);
      if (s == current)
        lo = mid;
      else {
        hi = mid;
        s_hi = s;
      }
    }
    if (current >= 0 && lo > start) out.push_back({start, lo, current});
    start = last = hi;
    current = s_hi;
    if (s_hi == states[k]) last = ts[k++];
  }
  if (current >= 0 && last > start) out.push_back({start, last, current});
}

void subdivide(const TripleTracer& tracer, int f, double t0, const Vec3& x0, double t1,
               const Vec3& x1, double bound, int depth, std::vector<double>& ts,
               std::vector<Vec3>& xs) {
  const double tm = 0.5 * (t0 + t1);
  const Vec3 xm = tracer.point(tm, f);
  const Vec3 chord = x1 - x0;
  const double cl = length(chord);
  const double off = cl > 0 ? length(cross(xm - x0, chord)) / cl : length(xm - x0);
  if (depth < kMaxDepth && off > bound && tm > t0 && tm < t1) {
    subdivide(tracer, f, t0, x0, tm, xm, bound, depth + 1, ts, xs);
    subdivide(tracer, f, tm, xm, t1, x1, bound, depth + 1, ts, xs);
    return;
  }
  ts.push_back(t1);
  xs.push_back(x1);
}

}  // namespace penumbra::discontinuity::detail
