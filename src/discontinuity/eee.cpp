// EEE events (eee.h). For an emitter edge e = E(t) = E0 + t (E1 - E0),
// t in [0, 1], and occluder edges a, b, the line through E(t) meeting the
// lines of a and b is the intersection of the planes (E(t), a) and
// (E(t), b): one line per t (the ruling of the quadric through E(t)), with
// direction d(t) = n_a(t) x n_b(t), n_x(t) the normal of plane (E(t), x).
// Along it, x = E(t) + lambda d(t), it meets a at lambda_a (parameter u_a
// along a) and b at lambda_b (u_b).
//
// A line carries the event when (the "cheap" conditions, closed forms of t):
//   0 < u_a < 1 and 0 < u_b < 1 (it touches both segments),
//   0 < lambda_a < lambda_b, d towards the emitter's front (the order
//     emitter, a, b: the triple is ordered, (e, b, a) is another one),
//   a and b are silhouette edges seen from E(t) (the line grazes them
//     rather than entering their objects; every point of the line but the
//     touching one is in the plane (E(t), a), on E(t)'s side of a before it
//     and on the other after it, so E(t) decides);
// and (the visibility conditions, exact segment-polygon tests over the
// face BVH, as the VE and EV visible-edge pass decides in its plane) no face
// crosses the line between E(t) and a, between a and b, or between b and
// the first face beyond b, the receiver, whose front must face the light.
//
// The triples: per emitter edge e and occluder edge a (an edge of a face
// critical_segments kept for the emitter, a silhouette seen from some point
// of e), every line meeting e and a beyond a lies in the convex region
// bounded by the emitter's plane and four planes: through a and either end
// of e (the sector around a opposite e's) and through e and either end of a
// (the sector around e holding a). The faces whose bounds meet it (a BVH
// query) give the candidate edges b, kept where the segment b itself meets
// the region, is skew to a and to e, and shares no vertex with a.
//
// Work whose answer is known is skipped, with the same output: a pair
// whose every segment from e to a one face crosses (blocks_every_segment),
// and a triple whose lines a proof piece by piece of t shows all blocked
// (TripleTracer::all_blocked). The visibility tests give the answers of
// walks over the face BVH without walking it: they scan lists holding every
// face a walk could meet (the faces whose boxes meet a convex region
// holding the segment, in the tree's order), each face tested as the walk
// tests it, the last blocker first.
//
// Along t: the cheap conditions on a grid of kCheapSamples intervals, their
// runs' ends found by bisection; inside each run, the visibility conditions
// and the receiver at the grid points and at the ends, and every change of
// receiver (or of visibility) between two samples found by bisection. Each
// stretch with one receiver is a piece of conic with exact end points (to
// the bisection's last bit, 2^-kBisections of e), subdivided until the
// curve's point at each chord's parameter midpoint lies within the
// deviation bound of the chord. What this misses: a run of any condition
// narrower than a grid interval that starts and ends between two samples
// (a stretch shorter than 1/kCheapSamples of e's parameter range).
//
// The files: this one enumerates the pairs and the triples, culls the
// blocked pairs and turns the traced stretches into segments;
// eee_tracing.cpp follows a triple's lines along t and cuts each stretch
// into chords; eee_visibility.cpp decides each line's visibility and
// receiver and proves triples blocked; eee_internal.h holds what they
// share.
#include "discontinuity/eee.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>

#include "discontinuity/eee_internal.h"

namespace penumbra::discontinuity {
using namespace detail;

namespace {

// Is the segment p0-p1 inside the region of half-spaces dot(x - q, n) >= -tol
// somewhere?
bool segment_in_region(const Vec3& p0, const Vec3& p1, const std::vector<Vec3>& points,
                       const std::vector<Vec3>& normals, double tol) {
  double lo = 0, hi = 1;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double g0 = dot(p0 - points[i], normals[i]) + tol * length(normals[i]);
    const double g1 = dot(p1 - points[i], normals[i]) + tol * length(normals[i]);
    if (g0 < 0 && g1 < 0) return false;
    if (g0 >= 0 && g1 >= 0) continue;
    const double s = g0 / (g0 - g1);
    if (g0 < 0)
      lo = std::max(lo, s);
    else
      hi = std::min(hi, s);
    if (lo > hi) return false;
  }
  return true;
}

// Is `edge` a silhouette edge seen from some point of e0-e1? Its status
// changes only where e0-e1 crosses the plane of one of its faces.
bool silhouette_somewhere(const scene::Scene& scene, const ObjectEdge& edge, const Vec3& e0,
                          const Vec3& e1, double tol) {
  std::vector<double> cuts{0.0, 1.0};
  for (int f : edge.faces) {
    const Frame& frame = scene.faces[std::size_t(f)].frame;
    const double h0 = frame.height(e0), h1 = frame.height(e1);
    if (h0 != h1) {
      const double s = h0 / (h0 - h1);
      if (s > 0 && s < 1) cuts.push_back(s);
    }
  }
  std::sort(cuts.begin(), cuts.end());
  for (double s : cuts)
    if (is_silhouette(scene, edge, e0 + (e1 - e0) * s, tol)) return true;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i)
    if (is_silhouette(scene, edge, e0 + (e1 - e0) * (0.5 * (cuts[i] + cuts[i + 1])), tol))
      return true;
  return false;
}

// Are the lines of p0-p1 and q0-q1 skew by more than tol (their distance)?
bool skew(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1, double tol) {
  const Vec3 c = cross(p1 - p0, q1 - q0);
  const double cl = length(c);
  if (!(cl > 1e-12 * length(p1 - p0) * length(q1 - q0))) return false;  // parallel
  return std::abs(dot(q0 - p0, c)) / cl > tol;
}

struct Pair {
  int edge_j = -1;  // emitter edge
  int a = -1;       // ObjectEdge id
};

}  // namespace

double eee_deviation_bound(const scene::Scene& scene) {
  const Bounds3 bounds = scene.bounds();
  double diameter = length(bounds.diagonal());
  for (const scene::PointLight& l : scene.point_lights)
    diameter = std::max(diameter, 2 * length(l.position - (bounds.lo + bounds.hi) * 0.5));
  if (!(diameter > 0)) diameter = 1;
  return kEeeDeviation * diameter;
}

void eee_segments(const scene::Scene& scene, const Topology& topology, const FaceBvh& bvh,
                  int emitter_index, const std::vector<int>& faces, const EeeTolerances& tol,
                  int first_curve, std::vector<CriticalSegment>& out, EeeStats& stats,
                  bool culls) {
  const scene::Face& emitter = scene.faces[std::size_t(emitter_index)];
  const int n = int(emitter.vertices.size());
  // The occluder edges: of the kept faces, with a part in front of the
  // emitter.
  std::vector<char> kept(scene.faces.size(), 0);
  for (int f : faces) kept[std::size_t(f)] = 1;
  std::vector<int> edges;
  for (int f : faces)
    for (int e : topology.face_edges[std::size_t(f)])
      if (e >= 0) edges.push_back(e);
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  std::erase_if(edges, [&](int id) {
    const ObjectEdge& e = topology.edges[std::size_t(id)];
    return !(emitter.frame.height(e.a) > tol.plane) && !(emitter.frame.height(e.b) > tol.plane);
  });
  const Bounds3 bounds = scene.bounds();
  const double far = 4 * length(bounds.diagonal()) + 1;

  std::vector<Pair> pairs;
  for (int j = 0; j < n; ++j)
    for (int a : edges) {
      const ObjectEdge& ea = topology.edges[std::size_t(a)];
      const Vec3 &e0 = emitter.vertices[std::size_t(j)],
                 &e1 = emitter.vertices[std::size_t((j + 1) % n)];
      if (!skew(e0, e1, ea.a, ea.b, tol.coplanar)) continue;
      if (!silhouette_somewhere(scene, ea, e0, e1, tol.plane)) continue;
      pairs.push_back({j, a});
    }
  stats.pairs += pairs.size();

  struct PairResult {
    std::vector<std::vector<Vec3>> curves;  // world points
    std::vector<std::array<int, 2>> edges;  // (a, b) ObjectEdge ids per curve
    std::vector<int> receivers;
    bool blocked = false;  // the pair's shaft blocked
    std::uint64_t blocked_triples = 0, triples = 0;
  };
  std::vector<PairResult> results(pairs.size());
  tbb::parallel_for(std::size_t(0), pairs.size(), [&](std::size_t pi) {
    const Pair& pr = pairs[pi];
    PairResult& res = results[pi];
    const Vec3 &e0 = emitter.vertices[std::size_t(pr.edge_j)],
               &e1 = emitter.vertices[std::size_t((pr.edge_j + 1) % n)];
    const ObjectEdge& ea = topology.edges[std::size_t(pr.a)];
    // One face (not a's, nor the emitter) across every segment from e to a:
    // every line of every triple of the pair is blocked between the
    // emitter and a, no stretch anywhere, and the triples are not looked
    // for. Such a face crosses the segment between the middles of e and a,
    // so the faces a walk over that segment meets are the ones to try.
    if (culls) {
      const double margin = kShaftMargin * tol.plane;
      res.blocked = bvh.any_on_segment((e0 + e1) * 0.5, (ea.a + ea.b) * 0.5, tol.plane, [&](int f) {
        if (f == emitter_index || std::find(ea.faces.begin(), ea.faces.end(), f) != ea.faces.end())
          return false;
        return blocks_every_segment(scene.faces[std::size_t(f)], e0, e1, ea.a, ea.b, tol.plane,
                                    margin);
      });
      if (res.blocked) return;
    }
    // The region of the lines meeting e and a beyond a (the header).
    std::vector<Vec3> points, normals;
    pair_region(e0, e1, ea, emitter.normal, points, normals);
    std::vector<int> near;
    bvh.query_half_spaces(points, normals, tol.plane, near);
    std::vector<int> bs;
    for (int f : near) {
      if (!kept[std::size_t(f)]) continue;
      for (int e : topology.face_edges[std::size_t(f)])
        if (e >= 0 && e != pr.a) bs.push_back(e);
    }
    std::sort(bs.begin(), bs.end());
    bs.erase(std::unique(bs.begin(), bs.end()), bs.end());
    // The faces that may block a segment from e to a, made at the first
    // triple.
    std::vector<int> shaft_ea;
    bool shaft_made = false;
    for (int b : bs) {
      const ObjectEdge& eb = topology.edges[std::size_t(b)];
      if (eb.vertex_a == ea.vertex_a || eb.vertex_a == ea.vertex_b || eb.vertex_b == ea.vertex_a ||
          eb.vertex_b == ea.vertex_b)
        continue;
      if (!skew(ea.a, ea.b, eb.a, eb.b, tol.coplanar) || !skew(e0, e1, eb.a, eb.b, tol.coplanar))
        continue;
      if (!segment_in_region(eb.a, eb.b, points, normals, tol.plane)) continue;
      if (!silhouette_somewhere(scene, eb, e0, e1, tol.plane)) continue;
      if (!shaft_made) {
        shaft_made = true;
        std::vector<Vec3> tp, tn;
        tetrahedron(e0, e1, ea.a, ea.b, tp, tn);
        bvh.query_half_spaces(tp, tn, tol.plane, shaft_ea);
      }
      const Triple tr{e0, e1, &ea, &eb, pr.a, b};
      TripleTracer tracer(scene, bvh, emitter, emitter_index, tr, tol, far, shaft_ea, near);
      if (culls && tracer.all_blocked()) {
        ++res.blocked_triples;
        continue;
      }
      ++res.triples;
      for (const TripleTracer::Stretch& s : tracer.run()) {
        std::vector<double> ts{s.t0};
        std::vector<Vec3> xs{tracer.point(s.t0, s.face)};
        subdivide(tracer, s.face, s.t0, xs[0], s.t1, tracer.point(s.t1, s.face), tol.deviation, 0,
                  ts, xs);
        if (xs.size() < 2) continue;
        res.curves.push_back(std::move(xs));
        res.edges.push_back({pr.a, b});
        res.receivers.push_back(s.face);
      }
    }
  });

  int curve = first_curve;
  for (std::size_t pi = 0; pi < pairs.size(); ++pi) {
    const PairResult& res = results[pi];
    stats.blocked_pairs += res.blocked ? 1 : 0;
    stats.blocked_triples += res.blocked_triples;
    stats.triples += res.triples;
    for (std::size_t c = 0; c < res.curves.size(); ++c) {
      const int f = res.receivers[c];
      const Frame& frame = scene.faces[std::size_t(f)].frame;
      const ObjectEdge &ea = topology.edges[std::size_t(res.edges[c][0])],
                       &eb = topology.edges[std::size_t(res.edges[c][1])];
      // Points closer than the length tolerance to the last one kept are
      // left out (the end point always stays), so that the pieces still
      // join.
      const std::vector<Vec3>& xs = res.curves[c];
      std::vector<Vec3> kept_points{xs.front()};
      for (std::size_t k = 1; k < xs.size(); ++k) {
        if (length(xs[k] - kept_points.back()) > tol.length)
          kept_points.push_back(xs[k]);
        else if (k + 1 == xs.size())
          kept_points.back() = xs[k];
      }
      std::vector<Vec2> local;
      for (const Vec3& x : kept_points) local.push_back(frame.to_local(x));
      bool any = false;
      for (std::size_t k = 0; k + 1 < local.size(); ++k) {
        if (!(length(kept_points[k + 1] - kept_points[k]) > tol.length)) continue;
        CriticalSegment seg;
        seg.face = f;
        seg.a = local[k];
        seg.b = local[k + 1];
        seg.degree = 2;
        seg.emitter = emitter_index;
        seg.kind = CurveKind::kEEE;
        seg.occluder = ea.face;
        seg.edge = ea.index;
        seg.occluder2 = eb.face;
        seg.edge2 = eb.index;
        seg.emitter_edge = pairs[pi].edge_j;
        seg.curve = curve;
        out.push_back(seg);
        ++stats.segments;
        any = true;
      }
      if (any) {
        ++stats.curves;
        ++curve;
      }
    }
  }
}

}  // namespace penumbra::discontinuity
