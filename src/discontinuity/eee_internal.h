// The parts of the EEE events (eee.h, eee.cpp says how they are found) that
// its three files share: the tolerances along the emitter edge, a triple and
// the line of one t, the regions and shafts of the BVH queries, and
// TripleTracer, which follows one triple's lines along t. Its members are
// defined in two files: the lines along t, their runs and the chords of the
// conics in eee_tracing.cpp; the visibility of a line (the segment tests
// over the face BVH, the receiver) and the proof that a triple is blocked
// all along in eee_visibility.cpp. The enumeration of the pairs and triples
// is eee.cpp's. Internal to the discontinuity module.
#pragma once

#include <cmath>
#include <vector>

#include "discontinuity/eee.h"
#include "discontinuity/face_bvh.h"
#include "discontinuity/topology.h"
#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity::detail {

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

// The line of the triple at t: through E(t), meeting the lines of a and b
// (not ok where the planes (E(t), a) and (E(t), b) coincide, E(t) is on a
// or b, or the line is parallel to one of them), oriented towards a.
Line line_at(const Triple& tr, double t);

// The four half-spaces dot(x - points[i], normals[i]) >= 0 of the
// tetrahedron p0 p1 q0 q1 (p and q skew: not flat), unit inward normals.
void tetrahedron(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                 std::vector<Vec3>& points, std::vector<Vec3>& normals);

// The region of the lines meeting e0-e1 and `edge` beyond the edge (the
// file comment of eee.cpp): half-spaces dot(x - points[i], normals[i]) >= 0.
void pair_region(const Vec3& e0, const Vec3& e1, const ObjectEdge& edge, const Vec3& emitter_normal,
                 std::vector<Vec3>& points, std::vector<Vec3>& normals);

// The faces of `faces` (in their order) whose boxes are not wholly beyond
// `tol` outside one of the half-spaces dot(x - points[i], normals[i]) >= 0
// (the normals any length: the distance is measured along their unit
// vectors).
std::vector<int> faces_meeting(const FaceBvh& bvh, const std::vector<int>& faces,
                               const std::vector<Vec3>& points, const std::vector<Vec3>& normals,
                               double tol);

// Does face `face` (convex) cross every segment from a point of p0-p1 to
// one of q0-q1, by `margin` at least? Then p0-p1 lies beyond
// tol + margin on one side of its plane and q0-q1 on the other, and the
// crossings of the four segments between their ends, whose convex hull
// holds every such segment's crossing (the tetrahedron's section), lie in
// the polygon farther than `margin` from its boundary. The margin is far
// above the rounding of any such segment's ends and crossing, so that each
// one's exact test (face_crosses) finds the crossing inside too.
bool blocks_every_segment(const scene::Face& face, const Vec3& p0, const Vec3& p1, const Vec3& q0,
                          const Vec3& q1, double tol, double margin);

// One triple (e, a, b): its lines along t, where they are seen and what
// they reach (the stretches of one receiver), or the proof that none is.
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

  std::vector<Stretch> run();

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

  // The receiver point of the line at t on face f's plane.
  Vec3 point(double t, int f) const;

 private:
  // ---- The proof that the lines are all blocked (eee_visibility.cpp).

  // Where the plane through E(t) and line `pivot` meets line `x` (its
  // parameter along x), as numerator and denominator.
  void fraction(double t, const ObjectEdge& x, const ObjectEdge& pivot, double& num,
                double& den) const;

  // The range of the parameter along x (of the plane through E(t) and
  // pivot) over t0..t1, grown by kProofMargin and clipped to [0, 1]; false
  // where the denominator may change sign (or be too small to trust).
  bool range(double t0, double t1, const ObjectEdge& x, const ObjectEdge& pivot, double& lo,
             double& hi) const;

  // Does a face of `candidates` (not one in `skip`; `last` first) cross every
  // segment from p0-p1 to q0-q1?
  bool shaft_blocked(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
                     const std::vector<int>& candidates, const std::vector<int>& skip,
                     int& last) const;

  // One piece t0..t1 of the proof, halved at `depth` < kProofDepth.
  bool all_blocked(double t0, double t1, int depth);

  // ---- The lines along t (eee_tracing.cpp).

  static double at(int i) { return double(i) / kCheapSamples; }

  // The cheap conditions (the file comment of eee.cpp) on the line at t, or
  // on the line l.
  bool cheap(double t) const;
  bool cheap(const Line& l) const;

  // Between `bad` and `good` (cheap false and true), the point nearest the
  // change with cheap true.
  double bisect_cheap(double bad, double good) const;

  // Inside a run of cheap-valid t from t0 to t1 (grid samples i..j inside
  // it): the stretches of one receiver.
  // `grid`: the lines at the grid points.
  void trace_run(double t0, int i, int j, double t1, const std::vector<Line>& grid,
                 std::vector<Stretch>& out);

  // ---- The visibility of one line (eee_visibility.cpp).

  // Does face f, not one in `skip`, cross the open segment u-v (its plane
  // strictly between the ends, the crossing inside the polygon) before the
  // fraction `below` along it, and would the walk over u-v visit it (its
  // own box, then every ancestor's, face_bvh.h)? That is the walk's test
  // of f; `s`: the crossing's fraction. The cheapest parts come first.
  bool face_crosses(int f, const Vec3& u, const Vec3& v, const std::vector<int>& skip, double& s,
                    double below = INFINITY) const;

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
               const std::vector<int>& candidates, int& last) const;

  // The nearest face other than those in `skip` that crosses the segment
  // u-v (a ray's reach, on a line meeting e and b, beyond b), or -1: the
  // least fraction along u-v, the first of equal ones in the BVH's fixed
  // order, as the walk over u-v finds it. The faces it would test are those
  // of beyond_b() (in the tree's order, as the walk that made `region`)
  // whose own box u-v meets.
  int nearest_crossing(const Vec3& u, const Vec3& v, const std::vector<int>& skip);

  // The faces of `region` whose boxes may meet the tetrahedron of a and b
  // (every segment of a line from a to b lies in both), made at the first
  // need.
  const std::vector<int>& shaft_ab();

  // The faces of `region` (in its order) whose boxes may meet the region of
  // the lines meeting e and b beyond b (every ray beyond b lies in both),
  // made at the first need.
  const std::vector<int>& beyond_b();

  // The receiver face of the line at t, or -1 where the line is blocked, the
  // receiver's back faces the light, or the cheap conditions fail.
  int state(double t);

  // The same for the line l (at some t), `cheap_ok`: the cheap conditions
  // known to hold (at the grid points of a run and its ends).
  int state(const Line& l, bool cheap_ok);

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
               std::vector<Vec3>& xs);

}  // namespace penumbra::discontinuity::detail
