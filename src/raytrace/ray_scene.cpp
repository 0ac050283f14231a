#include "raytrace/ray_scene.h"

#include <embree3/rtcore.h>
#include <pmmintrin.h>
#include <xmmintrin.h>

#include <algorithm>
#include <atomic>
#include <stdexcept>
#include <string>

namespace penumbra::raytrace {

namespace {
// Embree's context extended with the faces a segment query ignores.
struct IgnoreContext {
  RTCIntersectContext context;
  int face_a = -1, face_b = -1;
  // Packets: the face of each ray's far end, by the ray's id.
  const int* face_b_of = nullptr;
};
}  // namespace

struct RayScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<int> prim_face;  // Embree primitive id -> face index
};

namespace {
thread_local SegmentLog* tls_log = nullptr;
}
void set_thread_segment_log(SegmentLog* log) { tls_log = log; }

void set_ray_thread_flags() {
  _MM_SET_FLUSH_ZERO_MODE(_MM_FLUSH_ZERO_ON);
  _MM_SET_DENORMALS_ZERO_MODE(_MM_DENORMALS_ZERO_ON);
}

double RayScene::epsilon_for(const scene::Scene& s) { return 1e-6 * std::max(s.diameter(), 1e-30); }

RayScene::RayScene(const scene::Scene& s) : impl(std::make_unique<Impl>()) {
  eps = epsilon_for(s);
  impl->device = rtcNewDevice(nullptr);
  if (!impl->device) throw std::runtime_error("Embree: cannot create device");
  impl->scene = rtcNewScene(impl->device);
  rtcSetSceneBuildQuality(impl->scene, RTC_BUILD_QUALITY_HIGH);
  std::size_t tri_count = 0, vert_count = 0;
  for (const auto& f : s.faces) {
    tri_count += f.triangles.size();
    vert_count += f.vertices.size();
  }
  RTCGeometry geom = rtcNewGeometry(impl->device, RTC_GEOMETRY_TYPE_TRIANGLE);
  auto* verts = static_cast<float*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), vert_count));
  auto* idx = static_cast<unsigned*>(rtcSetNewGeometryBuffer(
      geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(unsigned), tri_count));
  std::size_t vbase = 0, t = 0;
  impl->prim_face.reserve(tri_count);
  for (std::size_t fi = 0; fi < s.faces.size(); ++fi) {
    const auto& f = s.faces[fi];
    for (std::size_t k = 0; k < f.vertices.size(); ++k) {
      verts[3 * (vbase + k) + 0] = float(f.vertices[k].x);
      verts[3 * (vbase + k) + 1] = float(f.vertices[k].y);
      verts[3 * (vbase + k) + 2] = float(f.vertices[k].z);
    }
    for (const auto& tri : f.triangles) {
      for (int j = 0; j < 3; ++j) idx[3 * t + j] = unsigned(vbase + tri[j]);
      impl->prim_face.push_back(int(fi));
      ++t;
    }
    vbase += f.vertices.size();
  }
  rtcSetGeometryUserData(geom, impl.get());
  rtcSetGeometryOccludedFilterFunction(geom, [](const RTCFilterFunctionNArguments* args) {
    const auto* ctx = reinterpret_cast<const IgnoreContext*>(args->context);
    const auto* self = static_cast<const Impl*>(args->geometryUserPtr);
    for (unsigned k = 0; k < args->N; ++k) {
      if (args->valid[k] != -1) continue;
      int face = self->prim_face[RTCHitN_primID(args->hit, args->N, k)];
      const int face_b =
          ctx->face_b_of ? ctx->face_b_of[RTCRayN_id(args->ray, args->N, k)] : ctx->face_b;
      if (face == ctx->face_a || face == face_b) args->valid[k] = 0;
    }
  });
  rtcCommitGeometry(geom);
  rtcAttachGeometry(impl->scene, geom);
  rtcReleaseGeometry(geom);
  rtcCommitScene(impl->scene);
}

RayScene::~RayScene() {
  if (impl->scene) rtcReleaseScene(impl->scene);
  if (impl->device) rtcReleaseDevice(impl->device);
}

namespace {
RTCRay make_segment_ray(const Vec3& a, const Vec3& b, double eps) {
  RTCRay r;
  Vec3 d = b - a;
  double len = length(d);
  r.org_x = float(a.x);
  r.org_y = float(a.y);
  r.org_z = float(a.z);
  r.dir_x = float(d.x);
  r.dir_y = float(d.y);
  r.dir_z = float(d.z);
  double rel = len > 0 ? eps / len : 0.5;
  r.tnear = float(std::min(rel, 0.5));
  r.tfar = float(std::max(1.0 - rel, 0.5));
  r.time = 0;
  r.mask = 0xFFFFFFFF;
  r.id = 0;
  r.flags = 0;
  return r;
}
}  // namespace

bool RayScene::occluded(const Vec3& a, const Vec3& b, int face_a, int face_b) const {
  IgnoreContext ctx;
  rtcInitIntersectContext(&ctx.context);
  ctx.face_a = face_a;
  ctx.face_b = face_b;
  RTCRay r = make_segment_ray(a, b, eps);
  rtcOccluded1(impl->scene, &ctx.context, &r);
  if (tls_log) {
    tls_log->a.push_back(a);
    tls_log->b.push_back(b);
    tls_log->face_a.push_back(face_a);
    tls_log->face_b.push_back(face_b);
  }
  return r.tfar < 0;  // Embree sets tfar to -inf on a hit
}

void RayScene::occluded_from(const Vec3& a, int face_a, const Vec3* b, const int* face_b,
                             std::size_t count, std::uint8_t* blocked) const {
  IgnoreContext ctx;
  rtcInitIntersectContext(&ctx.context);
  ctx.face_a = face_a;
  for (std::size_t first = 0; first < count; first += 8) {
    const std::size_t m = std::min<std::size_t>(8, count - first);
    RTCRay8 packet;
    alignas(32) int valid[8];
    for (std::size_t k = 0; k < 8; ++k) {
      valid[k] = k < m ? -1 : 0;
      const RTCRay r = make_segment_ray(a, b[first + (k < m ? k : 0)], eps);
      packet.org_x[k] = r.org_x;
      packet.org_y[k] = r.org_y;
      packet.org_z[k] = r.org_z;
      packet.dir_x[k] = r.dir_x;
      packet.dir_y[k] = r.dir_y;
      packet.dir_z[k] = r.dir_z;
      packet.tnear[k] = r.tnear;
      packet.tfar[k] = r.tfar;
      packet.time[k] = 0;
      packet.mask[k] = 0xFFFFFFFF;
      packet.id[k] = unsigned(k);
      packet.flags[k] = 0;
    }
    ctx.face_b_of = face_b + first;
    rtcOccluded8(valid, impl->scene, &ctx.context, &packet);
    for (std::size_t k = 0; k < m; ++k) blocked[first + k] = packet.tfar[k] < 0 ? 1 : 0;
  }
  if (tls_log)
    for (std::size_t k = 0; k < count; ++k) {
      tls_log->a.push_back(a);
      tls_log->b.push_back(b[k]);
      tls_log->face_a.push_back(face_a);
      tls_log->face_b.push_back(face_b[k]);
    }
}

void RayScene::occluded(const SegmentLog& seg, std::vector<std::uint8_t>& result) const {
  result.resize(seg.a.size());
  IgnoreContext ctx;
  rtcInitIntersectContext(&ctx.context);
  for (std::size_t k = 0; k < seg.a.size(); ++k) {
    ctx.face_a = seg.face_a[k];
    ctx.face_b = seg.face_b[k];
    RTCRay r = make_segment_ray(seg.a[k], seg.b[k], eps);
    rtcOccluded1(impl->scene, &ctx.context, &r);
    result[k] = r.tfar < 0 ? 1 : 0;
  }
}

Hit RayScene::intersect(const Vec3& origin, const Vec3& direction, double t_max) const {
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  RTCRayHit rh;
  Vec3 d = normalize(direction);
  rh.ray.org_x = float(origin.x);
  rh.ray.org_y = float(origin.y);
  rh.ray.org_z = float(origin.z);
  rh.ray.dir_x = float(d.x);
  rh.ray.dir_y = float(d.y);
  rh.ray.dir_z = float(d.z);
  rh.ray.tnear = 0;
  rh.ray.tfar = std::isfinite(t_max) ? float(t_max) : INFINITY;
  rh.ray.time = 0;
  rh.ray.mask = 0xFFFFFFFF;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl->scene, &ctx, &rh);
  Hit h;
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return h;
  h.found = true;
  h.face = impl->prim_face[rh.hit.primID];
  h.t = rh.ray.tfar;
  h.point = origin + d * h.t;
  return h;
}

}  // namespace penumbra::raytrace
