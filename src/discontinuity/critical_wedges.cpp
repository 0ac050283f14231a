// The wedges of one task, an emitter and one occluder object
// (critical_internal.h; critical.cpp's file comment says which): EV wedges
// of the emitter's vertices (a point light's one) with the object's
// silhouette edges, VE wedges of its vertices with the emitter's edges, the
// face-plane events of its faces, each traced by the visible-edge pass of
// wedge.cpp; then the segments, the coincident ones of figure 6 united as
// degree 1.
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include "discontinuity/critical_internal.h"
#include "discontinuity/wedge.h"

namespace penumbra::discontinuity::detail {
namespace {

// The segment every curve of one wedge starts from: its kind and sources,
// degree 1 where an edge of the other side lies in the wedge's plane
// (Heckbert's figure 6: the two events coincide and the radiosity's
// derivative jumps), 2 otherwise.
CriticalSegment wedge_prototype(CurveKind kind, bool coincident, int emitter, int occluder, int vertex,
                                int edge) {
  CriticalSegment proto;
  proto.degree = coincident ? 1 : 2;
  proto.emitter = emitter;
  proto.kind = kind;
  proto.occluder = occluder;
  proto.vertex = vertex;
  proto.edge = edge;
  return proto;
}

// The ranges of s in [0, 1] where occluder vertex v is on its object's
// silhouette seen from D(s) = d0 + s (d1 - d0): where one of its edges is a
// silhouette edge. Elsewhere the lines through v from the emitter edge pass
// through the object's inside next to v (entering or leaving it at v, which
// the visibility pass cannot see, as every face at v meets the wedge plane
// along a single line of the family): no VE event there.
std::vector<std::pair<double, double>> silhouette_ranges(const scene::Scene& scene,
                                                         const Topology& topology,
                                                         const ObjectVertex& v, const Vec3& d0,
                                                         const Vec3& d1, double tolerance) {
  std::vector<double> cuts{0.0, 1.0};
  for (int k : v.edges)
    for (int f : topology.edges[std::size_t(k)].faces) {
      const Frame& frame = scene.faces[std::size_t(f)].frame;
      const double h0 = frame.height(d0), h1 = frame.height(d1);
      if (h0 == h1) continue;
      // Where D(s) crosses the face's plane, and the tolerance band around it.
      for (double h : {0.0, tolerance, -tolerance}) {
        const double s = (h0 - h) / (h0 - h1);
        if (s > 0 && s < 1) cuts.push_back(s);
      }
    }
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  std::vector<std::pair<double, double>> out;
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1], mid = 0.5 * (a + b);
    const Vec3 p = d0 + (d1 - d0) * mid;
    bool on = false;
    for (int k : v.edges)
      on = on || is_silhouette(scene, topology.edges[std::size_t(k)], p, tolerance);
    if (!on) continue;
    if (!out.empty() && out.back().second == a)
      out.back().second = b;
    else
      out.push_back({a, b});
  }
  return out;
}

class UnitRunner {
 public:
  UnitRunner(const Context& ctx_, const Unit& unit_, UnitResult& result_)
      : ctx(ctx_), unit(unit_), result(result_) {}

  // Enumerates the unit's wedges, traces them (in parallel: one object may
  // hold most of a scene), then emits their segments in enumeration order.
  void run() {
    collect_generators();
    if (unit.emitter >= 0) {
      enumerate_polygon_emitter();
      enumerate_face_planes();
    } else
      enumerate_point_light();
    tbb::parallel_for(std::size_t(0), jobs.size(), [&](std::size_t i) { trace(jobs[i]); });
    for (const Job& job : jobs) {
      ++result.stats.wedges;
      result.stats.face_visits += job.visits;
      emit(job);
    }
    flush_coincident();
  }

 private:
  void collect_generators() {
    for (int f : unit.faces) {
      for (int e : ctx.topology.face_edges[std::size_t(f)])
        if (e >= 0) edges.push_back(e);
      for (int v : ctx.topology.face_vertices[std::size_t(f)]) vertices.push_back(v);
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    std::sort(vertices.begin(), vertices.end());
    vertices.erase(std::unique(vertices.begin(), vertices.end()), vertices.end());
  }

  struct Job {
    Wedge wedge;
    CriticalSegment proto;
    int group_j = -1, group_k = -1;  // coincidence group, or -1
    std::vector<WedgeSegment> found;
    std::uint64_t visits = 0;
  };

  // The wedge plane's unit normal; false for a degenerate wedge (the centre
  // on the generator's line), with the same test as wedge_regions.
  static bool plane_of(const Wedge& w, Vec3& normal) {
    const Vec3 e0 = w.d0 - w.c, e1 = w.d1 - w.c;
    const double l0 = length(e0), l1 = length(e1);
    if (!(l0 > 0) || !(l1 > 0)) return false;
    const Vec3 n = cross(e0, e1);
    const double len = length(n);
    if (!(len > 1e-12 * l0 * l1)) return false;
    normal = n / len;
    return true;
  }

  // Gathers the faces that may meet the wedge and runs the visibility pass.
  void trace(Job& job) const {
    Vec3 normal;
    std::vector<std::vector<Vec3>> regions;
    if (!wedge_regions(job.wedge, ctx.centre, ctx.radius, normal, regions)) return;
    std::vector<int> candidates;
    for (const auto& region : regions)
      ctx.bvh.query_region({region, normal}, ctx.plane_tolerance, candidates);
    std::sort(candidates.begin(), candidates.end());
    candidates.erase(std::unique(candidates.begin(), candidates.end()), candidates.end());
    job.visits = candidates.size();
    wedge_segments(job.wedge, ctx.scene, candidates, {ctx.plane_tolerance, ctx.length_tolerance},
                   job.found);
  }

  void emit(const Job& job) {
    for (const WedgeSegment& s : job.found) {
      if (job.group_j >= 0) {
        coincident.push_back({{job.group_j, job.group_k}, s.face, s.a, s.b, job.proto});
        continue;
      }
      CriticalSegment c = job.proto;
      c.face = s.face;
      const Frame& frame = ctx.scene.faces[std::size_t(s.face)].frame;
      c.a = frame.to_local(s.a);
      c.b = frame.to_local(s.b);
      result.segments.push_back(c);
    }
  }

  void enumerate_polygon_emitter() {
    const scene::Face& e = ctx.scene.faces[std::size_t(unit.emitter)];
    const int n = int(e.vertices.size());
    auto height = [&](const Vec3& p) { return e.frame.height(p); };
    const double tol = ctx.plane_tolerance;

    // EV: emitter vertex j, occluder silhouette edge.
    for (int j = 0; j < n; ++j) {
      const Vec3& apex = e.vertices[std::size_t(j)];
      for (int id : edges) {
        const ObjectEdge& edge = ctx.topology.edges[std::size_t(id)];
        // The edge's part in front of the emitter: light leaves only there.
        const double ha = height(edge.a), hb = height(edge.b);
        if (!(ha > tol) && !(hb > tol)) continue;
        if (!is_silhouette(ctx.scene, edge, apex, tol)) continue;
        Wedge w;
        w.kind = WedgeKind::kEV;
        w.c = apex;
        w.d0 = edge.a;
        w.d1 = edge.b;
        if (ha < 0) w.d0 = edge.a + (edge.b - edge.a) * (ha / (ha - hb));
        if (hb < 0) w.d1 = edge.a + (edge.b - edge.a) * (ha / (ha - hb));
        w.skip_faces = edge.faces;
        w.skip_faces.push_back(unit.emitter);
        Vec3 normal;
        if (!plane_of(w, normal)) continue;
        // Coincidence (figure 6): an emitter edge at j (j-1..j or j..j+1)
        // lying in this wedge's plane.
        int group_j = -1;
        for (int jj : {j, (j + n - 1) % n}) {
          const Vec3& far = e.vertices[std::size_t(jj == j ? (j + 1) % n : jj)];
          if (std::abs(dot(far - apex, normal)) <= ctx.coplanar_tolerance) {
            group_j = jj;
            break;
          }
        }
        jobs.push_back({std::move(w),
                        wedge_prototype(CurveKind::kEV, group_j >= 0, unit.emitter, edge.face, j, edge.index),
                        group_j, id, {}, 0});
      }
    }

    // VE: occluder vertex, emitter edge J.
    for (int id : vertices) {
      const ObjectVertex& v = ctx.topology.vertices[std::size_t(id)];
      if (!(height(v.p) > tol)) continue;
      for (int jj = 0; jj < n; ++jj) {
        Wedge w;
        w.kind = WedgeKind::kVE;
        w.c = v.p;
        w.d0 = e.vertices[std::size_t(jj)];
        w.d1 = e.vertices[std::size_t((jj + 1) % n)];
        w.skip_faces = v.faces;
        w.skip_faces.push_back(unit.emitter);
        w.allowed = silhouette_ranges(ctx.scene, ctx.topology, v, w.d0, w.d1, tol);
        if (w.allowed.empty()) continue;  // never on the silhouette
        if (w.allowed.size() == 1 && w.allowed[0].first == 0 && w.allowed[0].second == 1)
          w.allowed.clear();  // always
        Vec3 normal;
        if (!plane_of(w, normal)) continue;
        // Coincidence: an occluder edge at v lying in this wedge's plane.
        int group_k = -1;
        for (int k : v.edges) {
          const ObjectEdge& edge = ctx.topology.edges[std::size_t(k)];
          const Vec3& far = edge.vertex_a == id ? edge.b : edge.a;
          if (std::abs(dot(far - v.p, normal)) <= ctx.coplanar_tolerance) {
            group_k = k;
            break;
          }
        }
        jobs.push_back({std::move(w),
                        wedge_prototype(CurveKind::kVE, group_k >= 0, unit.emitter, v.face, v.index, jj),
                        group_k >= 0 ? jj : -1, group_k, {}, 0});
      }
    }
  }

  // The face-plane events of the unit's faces (the header's third family):
  // per chord of the emitter cut by a face's plane, EV wedges from the
  // chord's two ends through the face's edges that have the end on their
  // inner side, and VE wedges from the chord through each vertex of the face,
  // on the lines where the vertex is tangent to the face. All lie in the
  // face's plane; their segments are degree 1.
  void enumerate_face_planes() {
    const scene::Face& e = ctx.scene.faces[std::size_t(unit.emitter)];
    const std::size_t n = e.vertices.size();
    const double tol = ctx.plane_tolerance;
    for (int f : unit.faces) {
      const scene::Face& face = ctx.scene.faces[std::size_t(f)];
      // A face reaching behind the emitter's plane is not seen past it.
      bool behind = false;
      for (const Vec3& p : face.vertices) behind = behind || e.frame.height(p) < -tol;
      if (behind) continue;
      // The emitter's vertices against the face's plane; an emitter edge in
      // the plane is the coplanar case of figure 6, which the EV and VE
      // wedges already give as degree 1.
      std::vector<double> h(n);
      bool coplanar_edge = false;
      for (std::size_t j = 0; j < n; ++j) {
        h[j] = face.frame.height(e.vertices[j]);
        if (std::abs(h[j]) <= ctx.coplanar_tolerance) h[j] = 0;
      }
      for (std::size_t j = 0; j < n; ++j)
        coplanar_edge = coplanar_edge || (h[j] == 0 && h[(j + 1) % n] == 0);
      if (coplanar_edge) continue;
      // The chords: where the emitter's boundary crosses the plane, in order
      // along the plane's trace, paired even-odd (a convex emitter has one).
      std::vector<Vec3> cuts;
      for (std::size_t j = 0; j < n; ++j) {
        const double ha = h[j], hb = h[(j + 1) % n];
        if (ha == 0 && ((h[(j + n - 1) % n] > 0) != (hb > 0))) cuts.push_back(e.vertices[j]);
        if (ha != 0 && hb != 0 && (ha > 0) != (hb > 0))
          cuts.push_back(e.vertices[j] +
                         (e.vertices[(j + 1) % n] - e.vertices[j]) * (ha / (ha - hb)));
      }
      if (cuts.size() < 2) continue;
      const Vec3 along = normalize(cross(face.normal, e.normal));
      std::sort(cuts.begin(), cuts.end(),
                [&](const Vec3& a, const Vec3& b) { return dot(a, along) < dot(b, along); });
      const std::size_t m = face.vertices.size();
      for (std::size_t c = 0; c + 1 < cuts.size(); c += 2) {
        const Vec3 p0 = cuts[c], p1 = cuts[c + 1];
        if (!(length(p1 - p0) > ctx.length_tolerance)) continue;
        CriticalSegment proto;
        proto.degree = 1;
        proto.emitter = unit.emitter;
        proto.kind = CurveKind::kPlane;
        proto.occluder = f;
        // EV: a chord end as apex, a face edge with the end on its inner side
        // (the rays through it leave the face: they reach the far side).
        for (const Vec3& apex : {p0, p1})
          for (std::size_t k = 0; k < m; ++k) {
            const Vec3 &a = face.vertices[k], &b = face.vertices[(k + 1) % m];
            const Vec3 outward = cross(b - a, face.normal);
            if (!(dot(apex - a, outward) < -tol * length(outward))) continue;
            const int id = ctx.topology.face_edges[std::size_t(f)][k];
            Wedge w;
            w.kind = WedgeKind::kEV;
            w.c = apex;
            w.d0 = a;
            w.d1 = b;
            if (id >= 0) w.skip_faces = ctx.topology.edges[std::size_t(id)].faces;
            w.skip_faces.push_back(f);
            w.skip_faces.push_back(unit.emitter);
            std::sort(w.skip_faces.begin(), w.skip_faces.end());
            w.skip_faces.erase(std::unique(w.skip_faces.begin(), w.skip_faces.end()),
                               w.skip_faces.end());
            Vec3 normal;
            if (!plane_of(w, normal)) continue;
            CriticalSegment pr = proto;
            pr.edge = int(k);
            jobs.push_back({std::move(w), pr, -1, -1, {}, 0});
          }
        // VE: the chord as generator, a face vertex where the lines from the
        // chord through it touch the face without entering it (its two edges
        // on one side of the line).
        for (std::size_t k = 0; k < m; ++k) {
          const Vec3 &v = face.vertices[k], &prev = face.vertices[(k + m - 1) % m],
                     &next = face.vertices[(k + 1) % m];
          // side(s) of edge neighbour q: sign of (v - D(s)) x (q - v) . n,
          // linear in s.
          auto side = [&](const Vec3& q, double s_) {
            return dot(cross(v - (p0 + (p1 - p0) * s_), q - v), face.normal);
          };
          std::vector<double> breaks{0.0, 1.0};
          for (const Vec3* q : {&prev, &next}) {
            const double s0 = side(*q, 0), s1 = side(*q, 1);
            if (s0 != s1) {
              const double t = s0 / (s0 - s1);
              if (t > 0 && t < 1) breaks.push_back(t);
            }
          }
          std::sort(breaks.begin(), breaks.end());
          std::vector<std::pair<double, double>> allowed;
          for (std::size_t i = 0; i + 1 < breaks.size(); ++i) {
            const double mid = 0.5 * (breaks[i] + breaks[i + 1]);
            if ((side(prev, mid) > 0) != (side(next, mid) > 0)) continue;  // enters the face
            if (!allowed.empty() && allowed.back().second == breaks[i])
              allowed.back().second = breaks[i + 1];
            else
              allowed.push_back({breaks[i], breaks[i + 1]});
          }
          if (allowed.empty()) continue;
          if (allowed.size() == 1 && allowed[0].first == 0 && allowed[0].second == 1)
            allowed.clear();
          const int id = ctx.topology.face_vertices[std::size_t(f)][k];
          Wedge w;
          w.kind = WedgeKind::kVE;
          w.c = v;
          w.d0 = p0;
          w.d1 = p1;
          w.skip_faces = ctx.topology.vertices[std::size_t(id)].faces;
          w.skip_faces.push_back(unit.emitter);
          w.allowed = std::move(allowed);
          Vec3 normal;
          if (!plane_of(w, normal)) continue;
          CriticalSegment pr = proto;
          pr.vertex = int(k);
          jobs.push_back({std::move(w), pr, -1, -1, {}, 0});
        }
      }
    }
  }

  void enumerate_point_light() {
    const int light = -1 - unit.emitter;
    const Vec3 apex = ctx.scene.point_lights[std::size_t(light)].position;
    for (int id : edges) {
      const ObjectEdge& edge = ctx.topology.edges[std::size_t(id)];
      if (!is_silhouette(ctx.scene, edge, apex, ctx.plane_tolerance)) continue;
      Wedge w;
      w.kind = WedgeKind::kEV;
      w.c = apex;
      w.d0 = edge.a;
      w.d1 = edge.b;
      w.skip_faces = edge.faces;
      Vec3 normal;
      if (!plane_of(w, normal)) continue;
      CriticalSegment proto;
      proto.degree = 0;
      proto.emitter = unit.emitter;
      proto.kind = CurveKind::kEV;
      proto.occluder = edge.face;
      proto.vertex = 0;  // the light's one vertex
      proto.edge = edge.index;
      jobs.push_back({std::move(w), proto, -1, -1, {}, 0});
    }
  }

  // The segments of one coincidence group (emitter edge J, occluder edge K)
  // on one receiver lie on one line (the group's plane meets the receiver's
  // plane in it): their union, emitted once as degree 1, in order of first
  // appearance. The merged segment takes the generators of the group's first
  // wedge.
  void flush_coincident() {
    std::vector<char> done(coincident.size(), 0);
    for (std::size_t i = 0; i < coincident.size(); ++i) {
      if (done[i]) continue;
      const Coincident& first = coincident[i];
      const Vec3 origin = first.a;
      const Vec3 dir = normalize(first.b - first.a);
      std::vector<std::pair<double, double>> spans;
      for (std::size_t k = i; k < coincident.size(); ++k) {
        const Coincident& c = coincident[k];
        if (done[k] || c.group != first.group || c.face != first.face) continue;
        done[k] = 1;
        double ta = dot(c.a - origin, dir), tb = dot(c.b - origin, dir);
        if (ta > tb) std::swap(ta, tb);
        spans.push_back({ta, tb});
      }
      std::sort(spans.begin(), spans.end());
      std::vector<std::pair<double, double>> merged;
      for (const auto& s : spans) {
        if (!merged.empty() && s.first <= merged.back().second + ctx.length_tolerance)
          merged.back().second = std::max(merged.back().second, s.second);
        else
          merged.push_back(s);
      }
      const Frame& frame = ctx.scene.faces[std::size_t(first.face)].frame;
      for (const auto& m : merged) {
        CriticalSegment c = first.proto;
        c.face = first.face;
        c.degree = 1;
        c.a = frame.to_local(origin + dir * m.first);
        c.b = frame.to_local(origin + dir * m.second);
        result.segments.push_back(c);
      }
    }
  }

  struct Coincident {
    std::pair<int, int> group;  // (emitter edge, ObjectEdge id)
    int face;
    Vec3 a, b;
    CriticalSegment proto;
  };

  const Context& ctx;
  const Unit& unit;
  UnitResult& result;
  std::vector<int> edges, vertices;
  std::vector<Job> jobs;
  std::vector<Coincident> coincident;
};

}  // namespace

void trace_unit(const Context& ctx, const Unit& unit, UnitResult& result) {
  UnitRunner(ctx, unit, result).run();
}

}  // namespace penumbra::discontinuity::detail
