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
#include "discontinuity/eee.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"

namespace penumbra::discontinuity {
namespace {

// Grid intervals along the emitter edge for the cheap conditions and the
// visibility samples.
constexpr int kCheapSamples = 256;
// Bisection steps for every end point: from a grid interval (1/256) down to
// below the spacing of doubles near 1.
constexpr int kBisections = 56;
// Deepest subdivision of one stretch (2^24 chords: never reached by a
// conic within a face at the bound, a guard against a non-finite point).
constexpr int kMaxDepth = 24;
// The margin of a face that blocks a whole shaft (blocks_every_segment), in
// plane tolerances (1e-9 of the scene diameter): 1e-7 of the diameter, nine
// orders above the rounding of the points tested, far below any feature.
constexpr double kShaftMargin = 100;
// The pieces of t a proof that a triple's lines are all blocked halves
// down to (all_blocked): 2^-5 of e.
constexpr int kProofDepth = 5;
// The growth of the parameter ranges along a and b in that proof, and the
// least denominator it trusts (relative): far above their rounding.
constexpr double kProofMargin = 1e-7;

struct Triple {
  Vec3 e0, e1;
  const ObjectEdge* a = nullptr;
  const ObjectEdge* b = nullptr;
  int edge_a = -1, edge_b = -1;  // ObjectEdge ids
};

struct Line {
  bool ok = false;
  Vec3 p, d;
  double la = 0, lb = 0, ua = 0, ub = 0;
};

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

// The four half-spaces dot(x - points[i], normals[i]) >= 0 of the
// tetrahedron p0 p1 q0 q1 (p and q skew: not flat), unit inward normals.
void tetrahedron(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                 std::vector<Vec3>& points, std::vector<Vec3>& normals) {
  const Vec3 v[4] = {p0, p1, q0, q1};
  for (int i = 0; i < 4; ++i) {  // the face opposite v[i]
    const Vec3 &x = v[(i + 1) % 4], &y = v[(i + 2) % 4], &z = v[(i + 3) % 4];
    Vec3 n = normalize(cross(y - x, z - x));
    if (dot(v[i] - x, n) < 0) n = -n;
    points.push_back(x);
    normals.push_back(n);
  }
}

// The region of the lines meeting e0-e1 and `edge` beyond the edge (the
// header): half-spaces dot(x - points[i], normals[i]) >= 0.
void pair_region(const Vec3& e0, const Vec3& e1, const ObjectEdge& edge, const Vec3& emitter_normal,
                 std::vector<Vec3>& points, std::vector<Vec3>& normals) {
  const Vec3 da = edge.b - edge.a, de = e1 - e0;
  auto half = [&](const Vec3& q, const Vec3& nrm, const Vec3& inside, double sign) {
    const double s = dot(inside - q, nrm);
    points.push_back(q);
    normals.push_back(nrm * (s > 0 ? sign : -sign));
  };
  half(edge.a, cross(da, e0 - edge.a), e1, -1);  // opposite e1 across plane (edge, e0)
  half(edge.a, cross(da, e1 - edge.a), e0, -1);
  half(e0, cross(de, edge.a - e0), edge.b, 1);  // with the edge's b across plane (e, its a)
  half(e0, cross(de, edge.b - e0), edge.a, 1);
  points.push_back(e0);
  normals.push_back(emitter_normal);
}

// The faces of `faces` (in their order) whose boxes are not wholly beyond
// `tol` outside one of the half-spaces dot(x - points[i], normals[i]) >= 0
// (the normals any length: the distance is measured along their unit
// vectors).
std::vector<int> faces_meeting(const FaceBvh& bvh, const std::vector<int>& faces,
                               const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                               double tol) {
  std::vector<Vec3> units;
  for (const Vec3& n : normals) units.push_back(normalize(n));
  std::vector<int> out;
  for (int f : faces) {
    const Bounds3& b = bvh.face_box(f);
    const Vec3 c = (b.lo + b.hi) * 0.5, e = (b.hi - b.lo) * 0.5;
    bool meets = true;
    for (std::size_t i = 0; i < points.size() && meets; ++i) {
      const Vec3& n = units[i];
      const double r = std::abs(n.x) * e.x + std::abs(n.y) * e.y + std::abs(n.z) * e.z;
      meets = dot(c - points[i], n) + r >= -tol;
    }
    if (meets) out.push_back(f);
  }
  return out;
}

// Does face `face` (convex) cross every segment from a point of p0-p1 to
// one of q0-q1, by `margin` at least? Then p0-p1 lies beyond
// tol + margin on one side of its plane and q0-q1 on the other, and the
// crossings of the four segments between their ends, whose convex hull
// holds every such segment's crossing (the tetrahedron's section), lie in
// the polygon farther than `margin` from its boundary. The margin is far
// above the rounding of any such segment's ends and crossing, so that each
// one's exact test (face_crosses) finds the crossing inside too.
bool blocks_every_segment(const scene::Face& face, const Vec3& p0, const Vec3& p1, const Vec3& q0,
                          const Vec3& q1, double tol, double margin) {
  const double hp0 = face.frame.height(p0), hp1 = face.frame.height(p1),
               hq0 = face.frame.height(q0), hq1 = face.frame.height(q1);
  const double m = tol + margin;
  const bool p_above = hp0 > m && hp1 > m && hq0 < -m && hq1 < -m;
  const bool p_below = hp0 < -m && hp1 < -m && hq0 > m && hq1 > m;
  if (!p_above && !p_below) return false;
  if (!is_convex(face.local)) return false;
  const Vec3* ps[2] = {&p0, &p1};
  const Vec3* qs[2] = {&q0, &q1};
  const double hp[2] = {hp0, hp1}, hq[2] = {hq0, hq1};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 2; ++j) {
      const double s = hp[i] / (hp[i] - hq[j]);
      const Vec2 x = face.frame.to_local(*ps[i] + (*qs[j] - *ps[i]) * s);
      if (!point_in_polygon(face.local, x) || !(distance_to_boundary(face.local, x) > margin))
        return false;
    }
  return true;
}

class TripleTracer {
 public:
  // `shaft_ea`: the faces whose bounds may meet the tetrahedron of e and a
  // (every segment from e to a lies in it); `region`: those that may meet
  // the pair's region (every line meeting e and a, beyond a).
  TripleTracer(const scene::Scene& scene_, const FaceBvh& bvh_, const scene::Face& emitter_,
               int emitter_index_, const Triple& triple_, const EeeTolerances& tol_, double far_,
               const std::vector<int>& shaft_ea_, const std::vector<int>& region_)
      : scene(scene_),
        bvh(bvh_),
        emitter(emitter_),
        emitter_index(emitter_index_),
        tr(triple_),
        tol(tol_),
        far(far_),
        shaft_ea(shaft_ea_),
        region(region_) {
    skip_a = tr.a->faces;
    skip_a.push_back(emitter_index);
    skip_ab = tr.a->faces;
    skip_ab.insert(skip_ab.end(), tr.b->faces.begin(), tr.b->faces.end());
  }

  // The stretches of constant receiver, as (t0, t1, face), in order of t.
  struct Stretch {
    double t0, t1;
    int face;
  };

  std::vector<Stretch> run() {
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

  // Is every line of the triple, for every t in [0, 1], blocked between e
  // and a or between a and b (or outside a or b)? Then run() has no
  // stretch (every state is -1). Proved piece by piece of t, halving a piece
  // kProofDepth times at most: on t0..t1 the lines meet a between u_a(t0)
  // and u_a(t1) and b between u_b(t0) and u_b(t1) (each the meeting of a
  // line with a plane turning about the other line, a linear fraction of t:
  // monotone where its denominator keeps its sign), so the segments from e
  // to a lie in the tetrahedron of E(t0..t1) and that part of a, and those
  // from a to b in that of the parts of a and b; one face crossing every
  // segment of either blocks the piece (blocks_every_segment).
  bool all_blocked() { return all_blocked(0, 1, 0); }

 private:
  // Where the plane through E(t) and line `pivot` meets line `x` (its
  // parameter along x), as numerator and denominator.
  void fraction(double t, const ObjectEdge& x, const ObjectEdge& pivot, double& num,
                double& den) const {
    const Vec3 p = tr.e0 + (tr.e1 - tr.e0) * t;
    const Vec3 n = cross(pivot.b - pivot.a, pivot.a - p);
    num = dot(n, pivot.a - x.a);
    den = dot(n, x.b - x.a);
  }

  // The range of the parameter along x (of the plane through E(t) and
  // pivot) over t0..t1, grown by kProofMargin and clipped to [0, 1]; false
  // where the denominator may change sign (or be too small to trust).
  bool range(double t0, double t1, const ObjectEdge& x, const ObjectEdge& pivot, double& lo,
             double& hi) const {
    double n0, d0, n1, d1;
    fraction(t0, x, pivot, n0, d0);
    fraction(t1, x, pivot, n1, d1);
    const double scale = length(pivot.b - pivot.a) * length(x.b - x.a) *
                         (length(pivot.a - tr.e0) + length(tr.e1 - tr.e0));
    if (!(std::abs(d0) > kProofMargin * scale && std::abs(d1) > kProofMargin * scale &&
          (d0 > 0) == (d1 > 0)))
      return false;
    const double u0 = n0 / d0, u1 = n1 / d1;
    lo = std::max(0.0, std::min(u0, u1) - kProofMargin);
    hi = std::min(1.0, std::max(u0, u1) + kProofMargin);
    return true;
  }

  // Does a face of `candidates` (not one in `skip`; `last` first) cross every
  // segment from p0-p1 to q0-q1?
  bool shaft_blocked(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                     const std::vector<int>& candidates, const std::vector<int>& skip,
                     int& last) const {
    const double margin = kShaftMargin * tol.plane;
    if (last >= 0 &&
        blocks_every_segment(scene.faces[std::size_t(last)], p0, p1, q0, q1, tol.plane, margin))
      return true;
    for (int f : candidates) {
      if (f == last || std::find(skip.begin(), skip.end(), f) != skip.end()) continue;
      if (blocks_every_segment(scene.faces[std::size_t(f)], p0, p1, q0, q1, tol.plane, margin)) {
        last = f;
        return true;
      }
    }
    return false;
  }

  bool all_blocked(double t0, double t1, int depth) {
    double ua0, ua1, ub0, ub1;
    if (range(t0, t1, *tr.a, *tr.b, ua0, ua1) && range(t0, t1, *tr.b, *tr.a, ub0, ub1)) {
      if (!(ua0 < ua1) || !(ub0 < ub1)) return true;  // no line meets both segments
      const Vec3 da = tr.a->b - tr.a->a, db = tr.b->b - tr.b->a;
      const Vec3 a0 = tr.a->a + da * ua0, a1 = tr.a->a + da * ua1;
      if (shaft_blocked(tr.e0 + (tr.e1 - tr.e0) * t0, tr.e0 + (tr.e1 - tr.e0) * t1, a0, a1,
                        shaft_ea, skip_a, last_proof_a))
        return true;
      if (shaft_blocked(a0, a1, tr.b->a + db * ub0, tr.b->a + db * ub1, shaft_ab(), skip_ab,
                        last_proof_ab))
        return true;
    }
    if (depth == kProofDepth) return false;
    const double tm = 0.5 * (t0 + t1);
    return all_blocked(t0, tm, depth + 1) && all_blocked(tm, t1, depth + 1);
  }

 public:
  // The receiver point of the line at t on face f's plane.
  Vec3 point(double t, int f) const {
    const Line l = line_at(tr, t);
    const scene::Face& face = scene.faces[std::size_t(f)];
    const double lambda = dot(face.frame.origin - l.p, face.normal) / dot(l.d, face.normal);
    return l.p + l.d * lambda;
  }

 private:
  static double at(int i) { return double(i) / kCheapSamples; }

  bool cheap(double t) const { return cheap(line_at(tr, t)); }

  bool cheap(const Line& l) const {
    if (!l.ok) return false;
    if (!(l.ua > 0 && l.ua < 1 && l.ub > 0 && l.ub < 1)) return false;
    if (!(l.la > 0 && l.lb > l.la)) return false;
    if (!(dot(l.d, emitter.normal) > 0)) return false;
    return is_silhouette(scene, *tr.a, l.p, tol.plane) &&
           is_silhouette(scene, *tr.b, l.p, tol.plane);
  }

  // Between `bad` and `good` (cheap false and true), the point nearest the
  // change with cheap true.
  double bisect_cheap(double bad, double good) const {
    for (int k = 0; k < kBisections; ++k) {
      const double mid = 0.5 * (bad + good);
      if (mid == bad || mid == good) break;
      (cheap(mid) ? good : bad) = mid;
    }
    return good;
  }

  // Does face f, not one in `skip`, cross the open segment u-v (its plane
  // strictly between the ends, the crossing inside the polygon) before the
  // fraction `below` along it, and would the walk over u-v visit it (its
  // own box, then every ancestor's, face_bvh.h)? That is the walk's test
  // of f; `s`: the crossing's fraction. The cheapest parts come first.
  bool face_crosses(int f, const Vec3& u, const Vec3& v, const std::vector<int>& skip, double& s,
                    double below = INFINITY) const {
    const scene::Face& face = scene.faces[std::size_t(f)];
    const double hu = face.frame.height(u), hv = face.frame.height(v);
    if (!((hu > tol.plane && hv < -tol.plane) || (hu < -tol.plane && hv > tol.plane)))
      return false;
    s = hu / (hu - hv);
    if (!(s < below)) return false;
    if (std::find(skip.begin(), skip.end(), f) != skip.end()) return false;
    if (!FaceBvh::segment_meets(bvh.face_box(f), u, v, tol.plane)) return false;
    return point_in_polygon(face.local, face.frame.to_local(u + (v - u) * s));
  }

  // Does a face other than those in `skip` cross the open segment u-v?
  // The faces the walk over u-v would visit (face_bvh.h) and test are those
  // of `candidates` (a list that holds every face whose bounds may meet a
  // convex region holding u-v: any face crossing u-v does, its crossing
  // point inside its box) whose own box u-v meets; this tries them in turn.
  // `last`: the face that blocked the previous test of this kind (or -1),
  // tried first; the lines of neighbouring t mostly meet the same blocker,
  // and among furniture most are blocked. Either way the answer is the
  // walk's: some face blocks or none does.
  bool blocked(const Vec3& u, const Vec3& v, const std::vector<int>& skip,
               const std::vector<int>& candidates, int& last) const {
    double s = 0;
    if (last >= 0 && face_crosses(last, u, v, skip, s)) return true;
    for (int f : candidates)
      if (f != last && face_crosses(f, u, v, skip, s)) {
        last = f;
        return true;
      }
    return false;
  }

  // The nearest face other than those in `skip` that crosses the segment
  // u-v (a ray's reach, on a line meeting e and b, beyond b), or -1: the
  // least fraction along u-v, the first of equal ones in the BVH's fixed
  // order, as the walk over u-v finds it. The faces it would test are those
  // of beyond_b() (in the tree's order, as the walk that made `region`)
  // whose own box u-v meets.
  int nearest_crossing(const Vec3& u, const Vec3& v, const std::vector<int>& skip) {
    double s = 0, best = INFINITY;
    int nearest = -1;
    for (int f : beyond_b())
      if (face_crosses(f, u, v, skip, s, best)) {
        best = s;
        nearest = f;
      }
    return nearest;
  }

  // The faces of `region` whose boxes may meet the tetrahedron of a and b
  // (every segment of a line from a to b lies in both), made at the first
  // need.
  const std::vector<int>& shaft_ab() {
    if (!shaft_ab_made) {
      std::vector<Vec3> points, normals;
      tetrahedron(tr.a->a, tr.a->b, tr.b->a, tr.b->b, points, normals);
      shaft_ab_faces = faces_meeting(bvh, region, points, normals, tol.plane);
      shaft_ab_made = true;
    }
    return shaft_ab_faces;
  }

  // The faces of `region` (in its order) whose boxes may meet the region of
  // the lines meeting e and b beyond b (every ray beyond b lies in both),
  // made at the first need.
  const std::vector<int>& beyond_b() {
    if (!beyond_b_made) {
      std::vector<Vec3> points, normals;
      pair_region(tr.e0, tr.e1, *tr.b, emitter.normal, points, normals);
      beyond_b_faces = faces_meeting(bvh, region, points, normals, tol.plane);
      beyond_b_made = true;
    }
    return beyond_b_faces;
  }

  // The receiver face of the line at t, or -1 where the line is blocked, the
  // receiver's back faces the light, or the cheap conditions fail.
  int state(double t) { return state(line_at(tr, t), false); }

  // The same for the line l (at some t), `cheap_ok`: the cheap conditions
  // known to hold (at the grid points of a run and its ends).
  int state(const Line& l, bool cheap_ok) {
    if (!cheap_ok && !cheap(l)) return -1;
    const Vec3 xa = l.p + l.d * l.la, xb = l.p + l.d * l.lb;
    if (blocked(l.p, xa, skip_a, shaft_ea, last_a)) return -1;
    if (blocked(xa, xb, skip_ab, shaft_ab(), last_ab)) return -1;
    const int f = nearest_crossing(xb, xb + l.d * far, skip_ab);
    if (f < 0) return -1;
    const scene::Face& receiver = scene.faces[std::size_t(f)];
    if (!(dot(receiver.normal, l.d) < 0)) return -1;
    // b on the receiver (a box's bottom edge on the floor): the lines
    // through it reach the receiver at b itself, where the surface meets
    // the receiver's plane along b (a contact curve's line), no curve across
    // it.
    if (!(receiver.frame.height(xb) > tol.length)) return -1;
    return f;
  }

  // Inside a run of cheap-valid t from t0 to t1 (grid samples i..j inside
  // it): the stretches of one receiver.
  // `grid`: the lines at the grid points.
  void trace_run(double t0, int i, int j, double t1, const std::vector<Line>& grid,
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

  const scene::Scene& scene;
  const FaceBvh& bvh;
  const scene::Face& emitter;
  int emitter_index;
  const Triple& tr;
  const EeeTolerances& tol;
  double far;
  std::vector<int> skip_a, skip_ab;
  const std::vector<int>& shaft_ea;
  const std::vector<int>& region;
  std::vector<int> shaft_ab_faces, beyond_b_faces;
  bool shaft_ab_made = false, beyond_b_made = false;
  int last_proof_a = -1, last_proof_ab = -1;  // the last blockers of the proof's pieces
  // The last blockers of the two visibility tests.
  int last_a = -1, last_ab = -1;
};

// Appends the chords of the stretch t0..t1 on face f: split where the
// curve's point at the parameter midpoint is farther than the bound from the
// chord.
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
