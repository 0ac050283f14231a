// The visible-edge pass in the plane of one wedge (Heckbert 1992, 2.3,
// figure 8). See wedge.h for the parametrization.
#include "discontinuity/wedge.h"

#include <algorithm>
#include <cmath>

namespace penumbra::discontinuity {
namespace {

// A face this close to the generator (in lambda, which is 1 on the generator
// of an EV wedge and 0 at the vertex of a VE wedge) neither blocks nor
// receives. lambda is a ratio of distances along one line, so the band is
// relative: 1e-9 is far above the rounding of lambda (about 1e-15 times the
// conditioning of the 2-D cross products) and far below any feature a mesh
// could resolve.
constexpr double kLambdaBand = 1e-9;
// Pieces narrower than this in s (the parameter along the generator, in
// [0, 1]) lie along one line of the family: they block or receive nothing of
// positive measure. Also the smallest interval the envelope splits.
constexpr double kMinWidth = 1e-12;
// Keys (1/lambda) closer than this, relative, are equal: the lower face index
// wins (coplanar overlapping faces), and no crossing is looked for.
constexpr double kKeyEqual = 1e-12;

// One side of a linear constraint g = a lambda + b mu + c >= 0.
struct Constraint {
  double a, b, c;
};

// A face's chord cut to one region of the wedge plane: s in [sa, sb] with
// sa < sb, and the key (distance order along a line, larger = nearer the
// generator) linear in s.
struct Piece {
  int face = -1;
  double sa = 0, sb = 0, ka = 0, kb = 0;
  // The chord q0 q1 (3-D) with lambda and mu at its ends, for mapping s back
  // to a point: mu - s lambda = 0 is linear along the chord.
  Vec3 q0, q1;
  double l0 = 0, l1 = 0, m0 = 0, m1 = 0;
  // Where on this piece light reaches the receiver's front (s range).
  double ea = 0, eb = 0;

  double key(double s) const {
    if (sb == sa) return ka;
    return ka + (kb - ka) * ((s - sa) / (sb - sa));
  }
  Vec3 point(double s) const {
    const double den = (m1 - m0) - s * (l1 - l0);
    double u = den != 0 ? (s * l0 - m0) / den : 0.0;
    u = std::clamp(u, 0.0, 1.0);
    return q0 + (q1 - q0) * u;
  }
};

// Liang-Barsky: narrows [ulo, uhi] to where g0 + u (g1 - g0) >= 0.
bool clip(double g0, double g1, double& ulo, double& uhi) {
  if (g0 < 0 && g1 < 0) return false;
  if (g0 >= 0 && g1 >= 0) return true;
  const double t = g0 / (g0 - g1);
  if (g0 < 0)
    ulo = std::max(ulo, t);
  else
    uhi = std::min(uhi, t);
  return ulo < uhi;
}

struct Envelope {
  const std::vector<Piece>& pieces;
  std::vector<int> active;
  // Output runs: (s from, s to, piece).
  struct Run {
    double a, b;
    int piece;
  };
  std::vector<Run> runs;

  // The piece nearest the generator on [a, b], splitting where another piece
  // crosses it. Every active piece spans [a, b].
  void resolve(double a, double b, int depth) {
    const double mid = 0.5 * (a + b);
    int best = -1;
    double best_key = -INFINITY;
    for (int i : active) {
      const double k = pieces[std::size_t(i)].key(mid);
      const double tol = kKeyEqual * std::max(std::abs(k), std::abs(best_key));
      if (best < 0 || k > best_key + tol ||
          (k >= best_key - tol && pieces[std::size_t(i)].face < pieces[std::size_t(best)].face)) {
        best = i;
        best_key = k;
      }
    }
    std::vector<double> cuts;
    if (depth < 64 && b - a > 2 * kMinWidth) {
      const Piece& p = pieces[std::size_t(best)];
      for (int i : active) {
        if (i == best) continue;
        const Piece& q = pieces[std::size_t(i)];
        const double pa = p.key(a), pb = p.key(b), qa = q.key(a), qb = q.key(b);
        const double da = pa - qa, db = pb - qb;
        const double ta = kKeyEqual * std::max(std::abs(pa), std::abs(qa));
        const double tb = kKeyEqual * std::max(std::abs(pb), std::abs(qb));
        if ((da < -ta && db > tb) || (da > ta && db < -tb)) {
          const double s = a + (b - a) * (da / (da - db));
          if (s > a + kMinWidth && s < b - kMinWidth) cuts.push_back(s);
        }
      }
    }
    if (cuts.empty()) {
      runs.push_back({a, b, best});
      return;
    }
    std::sort(cuts.begin(), cuts.end());
    double from = a;
    for (double s : cuts) {
      if (s - from <= kMinWidth) continue;
      resolve(from, s, depth + 1);
      from = s;
    }
    if (b - from > kMinWidth)
      resolve(from, b, depth + 1);
    else if (!runs.empty())
      runs.back().b = b;
  }
};

}  // namespace

bool wedge_regions(const Wedge& wedge, const Vec3& centre, double radius, Vec3& normal,
                   std::vector<std::vector<Vec3>>& regions) {
  regions.clear();
  const Vec3 e0 = wedge.d0 - wedge.c, e1 = wedge.d1 - wedge.c;
  const double l0 = length(e0), l1 = length(e1);
  if (!(l0 > 0) || !(l1 > 0)) return false;
  const Vec3 u0 = e0 / l0, u1 = e1 / l1;
  const Vec3 n = cross(u0, u1);
  const double sin_angle = length(n);
  // The centre on the generator's line: the "plane" is undetermined.
  if (!(sin_angle > 1e-12)) return false;
  normal = n / sin_angle;
  // Far polygon C, C + R u0, C + R um, C + R u1 with um the bisector: each of
  // its chords is at least R cos(pi/4) from C, so R = sqrt(2) times the
  // farthest scene point reaches past the whole scene.
  Vec3 um = dot(u0, u1) > 0 ? normalize(u0 + u1) : normalize(cross(normal, u0 - u1));
  const double far = 1.5 * (length(wedge.c - centre) + radius) + 1e-300;
  const double sign = wedge.kind == WedgeKind::kEV ? 1.0 : -1.0;
  regions.push_back({wedge.c, wedge.c + u0 * (sign * far), wedge.c + um * (sign * far),
                     wedge.c + u1 * (sign * far)});
  // The EV cone holds the blocking triangle; a VE wedge's triangle is on the
  // other side of C.
  if (wedge.kind == WedgeKind::kVE) regions.push_back({wedge.c, wedge.d0, wedge.d1});
  return true;
}

void wedge_segments(const Wedge& wedge, const scene::Scene& scene, const std::vector<int>& faces,
                    const WedgeTolerances& tolerances, std::vector<WedgeSegment>& out) {
  // The wedge plane's 2-D frame: origin C, first axis towards D0.
  const Vec3 e0 = wedge.d0 - wedge.c, e1 = wedge.d1 - wedge.c;
  Vec3 n = cross(e0, e1);
  const double nl = length(n);
  if (!(nl > 0) || !(length(e0) > 0)) return;
  n = n / nl;
  const Vec3 u = normalize(e0), w = cross(n, u);
  auto to2 = [&](const Vec3& p) { return Vec2{dot(p - wedge.c, u), dot(p - wedge.c, w)}; };
  const Vec2 d0 = to2(wedge.d0), d1 = to2(wedge.d1), dd = d1 - d0;
  const double det = cross(d0, d1);  // > 0 by the choice of n
  if (!(det > 0)) return;
  auto lambda = [&](const Vec2& x) { return cross(x, dd) / det; };
  auto mu = [&](const Vec2& x) { return cross(d0, x) / det; };

  static const Constraint kBlocking[] = {
      {1, 0, -kLambdaBand}, {-1, 0, 1 - kLambdaBand}, {0, 1, 0}, {1, -1, 0}};
  static const Constraint kBeyondEV[] = {{1, 0, -(1 + kLambdaBand)}, {0, 1, 0}, {1, -1, 0}};
  static const Constraint kBeyondVE[] = {{-1, 0, -kLambdaBand}, {0, -1, 0}, {-1, 1, 0}};
  const bool ev = wedge.kind == WedgeKind::kEV;
  const Constraint* beyond = ev ? kBeyondEV : kBeyondVE;

  std::vector<Piece> blockers, receivers;
  std::vector<double> h;
  struct Crossing {
    double t;  // position along the face/plane line
    Vec3 p;
  };
  std::vector<Crossing> crossings;

  for (int f : faces) {
    if (std::find(wedge.skip_faces.begin(), wedge.skip_faces.end(), f) != wedge.skip_faces.end())
      continue;
    const scene::Face& face = scene.faces[std::size_t(f)];
    const std::size_t k = face.vertices.size();
    h.resize(k);
    bool above = false, below = false;
    for (std::size_t i = 0; i < k; ++i) {
      h[i] = dot(face.vertices[i] - wedge.c, n);
      above = above || h[i] > tolerances.plane;
      below = below || h[i] < -tolerances.plane;
    }
    // A face that only touches the plane (or lies in it) is grazed by the
    // lines of the wedge: it blocks and receives nothing of positive measure.
    if (!above || !below) continue;
    const Vec3 line = cross(n, face.normal);
    crossings.clear();
    for (std::size_t i = 0; i < k; ++i) {
      const std::size_t j = (i + 1) % k;
      // Half-open rule: a vertex on the plane counts as above, so a polygon
      // crossing the plane through a vertex gives each chord end once.
      const bool ai = h[i] >= -tolerances.plane, aj = h[j] >= -tolerances.plane;
      if (ai == aj) continue;
      Vec3 p;
      if (std::abs(h[i]) <= tolerances.plane)
        p = face.vertices[i];
      else if (std::abs(h[j]) <= tolerances.plane)
        p = face.vertices[j];
      else
        p = face.vertices[i] + (face.vertices[j] - face.vertices[i]) * (h[i] / (h[i] - h[j]));
      crossings.push_back({dot(p, line), p});
    }
    std::sort(crossings.begin(), crossings.end(),
              [](const Crossing& a, const Crossing& b) { return a.t < b.t; });
    // Which s range of this face's chords light reaches from the front.
    // EV: the light is C, a fixed point: the front sees it iff C is in front.
    // VE: the light point D(s) moves along the emitter edge; its height
    // above the face's plane is linear in s.
    const double hc = dot(wedge.c - face.vertices[0], face.normal);
    const double hd0 = dot(wedge.d0 - face.vertices[0], face.normal);
    const double hd1 = dot(wedge.d1 - face.vertices[0], face.normal);
    double ea = 0, eb = 1;
    if (ev) {
      if (!(hc > tolerances.plane)) eb = -1;  // never lit from the front
    } else {
      const double dh = hd1 - hd0;
      if (dh == 0) {
        if (!(hd0 > tolerances.plane)) eb = -1;
      } else {
        const double s_on = (tolerances.plane - hd0) / dh;  // height == tolerance
        if (dh > 0)
          ea = std::max(ea, s_on);
        else
          eb = std::min(eb, s_on);
      }
    }

    for (std::size_t c = 0; c + 1 < crossings.size(); c += 2) {
      const Vec3 q0 = crossings[c].p, q1 = crossings[c + 1].p;
      const Vec2 x0 = to2(q0), x1 = to2(q1);
      const double l0 = lambda(x0), l1 = lambda(x1), m0 = mu(x0), m1 = mu(x1);
      auto cut = [&](const Constraint* cs, std::size_t count, std::vector<Piece>& to,
                     bool is_receiver) {
        double ulo = 0, uhi = 1;
        for (std::size_t i = 0; i < count; ++i) {
          const Constraint& g = cs[i];
          if (!clip(g.a * l0 + g.b * m0 + g.c, g.a * l1 + g.b * m1 + g.c, ulo, uhi)) return;
        }
        const double la = l0 + (l1 - l0) * ulo, lb = l0 + (l1 - l0) * uhi;
        const double ma = m0 + (m1 - m0) * ulo, mb = m0 + (m1 - m0) * uhi;
        if (la == 0 || lb == 0) return;
        Piece p;
        p.face = f;
        p.sa = std::clamp(ma / la, 0.0, 1.0);
        p.sb = std::clamp(mb / lb, 0.0, 1.0);
        // Nearest the generator = largest key: EV beyond (lambda > 1) the
        // smallest lambda, VE beyond (lambda < 0) the smallest |lambda|.
        p.ka = ev ? 1 / la : -1 / la;
        p.kb = ev ? 1 / lb : -1 / lb;
        if (p.sa > p.sb) {
          std::swap(p.sa, p.sb);
          std::swap(p.ka, p.kb);
        }
        if (!(p.sb - p.sa > kMinWidth)) return;  // along one line of the family
        p.q0 = q0;
        p.q1 = q1;
        p.l0 = l0;
        p.l1 = l1;
        p.m0 = m0;
        p.m1 = m1;
        p.ea = is_receiver ? ea : 0;
        p.eb = is_receiver ? eb : -1;
        to.push_back(p);
      };
      cut(kBlocking, 4, blockers, false);
      cut(beyond, 3, receivers, true);
    }
  }
  if (receivers.empty()) return;

  // Unoccluded intervals of s: [0, 1] minus the blockers' spans.
  std::vector<std::pair<double, double>> blocked;
  for (const Piece& p : blockers) blocked.push_back({p.sa, p.sb});
  if (!wedge.allowed.empty()) {
    double from = 0;
    for (const auto& a : wedge.allowed) {
      if (a.first > from) blocked.push_back({from, a.first});
      from = std::max(from, a.second);
    }
    if (from < 1) blocked.push_back({from, 1.0});
  }
  std::sort(blocked.begin(), blocked.end());
  std::vector<std::pair<double, double>> merged;
  for (const auto& b : blocked) {
    if (!merged.empty() && b.first <= merged.back().second)
      merged.back().second = std::max(merged.back().second, b.second);
    else
      merged.push_back(b);
  }
  auto is_blocked = [&](double s) {
    auto it = std::upper_bound(merged.begin(), merged.end(), std::make_pair(s, double(INFINITY)));
    if (it == merged.begin()) return false;
    --it;
    return s >= it->first && s <= it->second;
  };

  std::vector<double> breaks{0.0, 1.0};
  for (const auto& b : merged) {
    breaks.push_back(b.first);
    breaks.push_back(b.second);
  }
  for (const Piece& p : receivers) {
    breaks.push_back(p.sa);
    breaks.push_back(p.sb);
    if (p.ea > 0 && p.ea < 1) breaks.push_back(p.ea);
    if (p.eb > 0 && p.eb < 1) breaks.push_back(p.eb);
  }
  std::sort(breaks.begin(), breaks.end());
  breaks.erase(std::unique(breaks.begin(), breaks.end()), breaks.end());

  Envelope env{receivers, {}, {}};
  for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
    const double a = breaks[i], b = breaks[i + 1];
    if (a < 0 || b > 1 || !(b - a > kMinWidth)) continue;
    const double mid = 0.5 * (a + b);
    if (is_blocked(mid)) continue;
    env.active.clear();
    for (std::size_t r = 0; r < receivers.size(); ++r)
      if (receivers[r].sa < mid && mid < receivers[r].sb) env.active.push_back(int(r));
    if (env.active.empty()) continue;
    env.resolve(a, b, 0);
  }

  // Runs of one piece that touch become one segment; runs where the piece's
  // front is not lit are dropped (their piece still hid what was behind it).
  bool open = false;
  int piece = -1;
  double from = 0, to = 0;
  auto flush = [&]() {
    if (!open) return;
    open = false;
    const Piece& p = receivers[std::size_t(piece)];
    WedgeSegment seg{p.face, p.point(from), p.point(to)};
    if (length(seg.b - seg.a) > tolerances.length) out.push_back(seg);
  };
  for (const auto& run : env.runs) {
    const Piece& p = receivers[std::size_t(run.piece)];
    const double mid = 0.5 * (run.a + run.b);
    const bool lit = p.ea < mid && mid < p.eb;
    if (!lit) {
      flush();
      continue;
    }
    if (open && run.piece == piece && run.a == to) {
      to = run.b;
      continue;
    }
    flush();
    open = true;
    piece = run.piece;
    from = run.a;
    to = run.b;
  }
  flush();
}

}  // namespace penumbra::discontinuity
