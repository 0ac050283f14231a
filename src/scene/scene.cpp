#include "scene/scene.h"

#include "geometry/polygon2_cgal.h"

namespace penumbra::scene {

Bounds3 Scene::bounds() const {
  Bounds3 b;
  for (const Face& f : faces) b.extend(polygon_bounds(f.vertices));
  for (const PointLight& l : point_lights) b.extend(l.position);
  return b;
}

namespace {
class Fnv1a {
 public:
  void bytes(const void* data, std::size_t n) {
    const auto* p = static_cast<const unsigned char*>(data);
    for (std::size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 0x100000001b3ULL;
  }
  void number(double x) {
    if (x == 0) x = 0;  // -0 and +0 are the same coordinate
    bytes(&x, sizeof x);
  }
  void integer(std::int64_t i) { bytes(&i, sizeof i); }
  void vec(const Vec3& v) {
    number(v.x);
    number(v.y);
    number(v.z);
  }
  void rgb(const Rgb& c) {
    for (int k = 0; k < 3; ++k) number(c[k]);
  }
  std::uint64_t value() const { return h; }

 private:
  std::uint64_t h = 0xcbf29ce484222325ULL;
};
}  // namespace

std::uint64_t content_hash(const Scene& scene) {
  Fnv1a f;
  f.integer(std::int64_t(scene.materials.size()));
  for (const Material& m : scene.materials) {
    f.rgb(m.reflectance);
    f.rgb(m.exitance);
  }
  f.integer(std::int64_t(scene.faces.size()));
  for (const Face& face : scene.faces) {
    f.integer(face.material);
    f.integer(face.object);
    f.integer(std::int64_t(face.vertices.size()));
    for (const Vec3& v : face.vertices) f.vec(v);
  }
  f.integer(std::int64_t(scene.point_lights.size()));
  for (const PointLight& l : scene.point_lights) {
    f.vec(l.position);
    f.rgb(l.intensity);
  }
  return f.value();
}

bool Scene::has_light() const {
  if (!point_lights.empty()) return true;
  for (const Face& f : faces)
    if (materials[f.material].emits()) return true;
  return false;
}

void finish_face(Face& face) {
  Vec3 n = newell_normal(face.vertices);
  face.area = 0.5 * length(n);
  face.normal = normalize(n);
  face.frame = Frame::of_polygon(face.vertices);
  face.local = to_local(face.frame, face.vertices);
  face.triangles = triangulate_polygon(face.local);
}

}  // namespace penumbra::scene
