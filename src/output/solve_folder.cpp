#include "output/solve_folder.h"

#include "output/field.h"
#include "output/gltf.h"
#include "output/image.h"
#include "output/ply.h"
#include "output/solution_io.h"
#include "raytrace/ray_scene.h"
#include "util/error.h"

namespace penumbra::output {

void write_solve_folder(const std::filesystem::path& out, const scene::Scene& scene,
                        const solve::Solution& s, bool image) {
  std::filesystem::create_directories(out);
  write_solution(out / "solution.json", s);
  double exposure = auto_exposure(scene, s);
  write_ply(out / "radiosity.ply", scene, s, exposure);
  write_gltf(out / "radiosity.glb", s, exposure);
  if (image) {
    raytrace::RayScene rays(scene);
    RadiosityField field(scene, s);
    Image picture = render(scene, rays, field, RenderOptions{});
    write_png(out / "image.png", picture);
    write_exr(out / "image.exr", picture);
  }
  write_stats(out / "stats.json", scene, s);
}

scene::Scene load_solution_scene(const solve::Solution& s) {
  scene::Scene scene = scene::load_scene(s.scene_path);
  if (scene.faces.size() != s.mesh.face_elements.size())
    throw InputError(s.scene_path, "scene changed since it was solved (face count differs)");
  return scene;
}

}  // namespace penumbra::output
