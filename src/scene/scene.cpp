#include "scene/scene.h"

#include "geometry/polygon2_cgal.h"

namespace penumbra::scene {

Bounds3 Scene::bounds() const {
  Bounds3 b;
  for (const Face& f : faces) b.extend(polygon_bounds(f.vertices));
  for (const PointLight& l : point_lights) b.extend(l.position);
  return b;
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
