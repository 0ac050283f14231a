// The visibility of the lines of an EEE triple (eee_internal.h, eee.cpp's
// file comment): the regions and shafts whose faces the tests scan, the
// exact segment-polygon tests that give the answers of walks over the face
// BVH (blocked between E(t) and a, between a and b, the receiver beyond b),
// and the proof, piece by piece of t, that one face blocks every line of a
// pair or a triple (blocks_every_segment, TripleTracer::all_blocked).
#include <algorithm>
#include <cmath>
#include <vector>

#include "discontinuity/eee_internal.h"
#include "geometry/polygon.h"

namespace penumbra::discontinuity::detail {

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

void TripleTracer::fraction(double t, const ObjectEdge& x, const ObjectEdge& pivot, double& num,
                            double& den) const {
  const Vec3 p = tr.e0 + (tr.e1 - tr.e0) * t;
  const Vec3 n = cross(pivot.b - pivot.a, pivot.a - p);
  num = dot(n, pivot.a - x.a);
  den = dot(n, x.b - x.a);
}

bool TripleTracer::range(double t0, double t1, const ObjectEdge& x, const ObjectEdge& pivot,
                         double& lo, double& hi) const {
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

bool TripleTracer::shaft_blocked(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1,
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

bool TripleTracer::all_blocked(double t0, double t1, int depth) {
  double ua0, ua1, ub0, ub1;
  if (range(t0, t1, *tr.a, *tr.b, ua0, ua1) && range(t0, t1, *tr.b, *tr.a, ub0, ub1)) {
    if (!(ua0 < ua1) || !(ub0 < ub1)) return true;  // no line meets both segments
    const Vec3 da = tr.a->b - tr.a->a, db = tr.b->b - tr.b->a;
    const Vec3 a0 = tr.a->a + da * ua0, a1 = tr.a->a + da * ua1;
    if (shaft_blocked(tr.e0 + (tr.e1 - tr.e0) * t0, tr.e0 + (tr.e1 - tr.e0) * t1, a0, a1, shaft_ea,
                      skip_a, last_proof_a))
      return true;
    if (shaft_blocked(a0, a1, tr.b->a + db * ub0, tr.b->a + db * ub1, shaft_ab(), skip_ab,
                      last_proof_ab))
      return true;
  }
  if (depth == kProofDepth) return false;
  const double tm = 0.5 * (t0 + t1);
  return all_blocked(t0, tm, depth + 1) && all_blocked(tm, t1, depth + 1);
}

bool TripleTracer::face_crosses(int f, const Vec3& u, const Vec3& v, const std::vector<int>& skip,
                                double& s, double below) const {
  const scene::Face& face = scene.faces[std::size_t(f)];
  const double hu = face.frame.height(u), hv = face.frame.height(v);
  if (!((hu > tol.plane && hv < -tol.plane) || (hu < -tol.plane && hv > tol.plane))) return false;
  s = hu / (hu - hv);
  if (!(s < below)) return false;
  if (std::find(skip.begin(), skip.end(), f) != skip.end()) return false;
  if (!FaceBvh::segment_meets(bvh.face_box(f), u, v, tol.plane)) return false;
  return point_in_polygon(face.local, face.frame.to_local(u + (v - u) * s));
}

bool TripleTracer::blocked(const Vec3& u, const Vec3& v, const std::vector<int>& skip,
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

int TripleTracer::nearest_crossing(const Vec3& u, const Vec3& v, const std::vector<int>& skip) {
  double s = 0, best = INFINITY;
  int nearest = -1;
  for (int f : beyond_b())
    if (face_crosses(f, u, v, skip, s, best)) {
      best = s;
      nearest = f;
    }
  return nearest;
}

const std::vector<int>& TripleTracer::shaft_ab() {
  if (!shaft_ab_made) {
    std::vector<Vec3> points, normals;
    tetrahedron(tr.a->a, tr.a->b, tr.b->a, tr.b->b, points, normals);
    shaft_ab_faces = faces_meeting(bvh, region, points, normals, tol.plane);
    shaft_ab_made = true;
  }
  return shaft_ab_faces;
}

const std::vector<int>& TripleTracer::beyond_b() {
  if (!beyond_b_made) {
    std::vector<Vec3> points, normals;
    pair_region(tr.e0, tr.e1, *tr.b, emitter.normal, points, normals);
    beyond_b_faces = faces_meeting(bvh, region, points, normals, tol.plane);
    beyond_b_made = true;
  }
  return beyond_b_faces;
}

int TripleTracer::state(double t) { return state(line_at(tr, t), false); }

int TripleTracer::state(const Line& l, bool cheap_ok) {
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

}  // namespace penumbra::discontinuity::detail
