#include "output/solve_folder.h"

#include <stdexcept>
#include <string>

#include "output/field.h"
#include "output/gltf.h"
#include "output/image.h"
#include "output/ply.h"
#include "output/solution_io.h"
#include "raytrace/ray_scene.h"
#include "util/error.h"
#include "util/output_folder.h"

namespace penumbra::output {

void write_solve_folder(const std::filesystem::path& out, const scene::Scene& scene,
                        const pipeline::Solution& s, bool image) {
  // Everything is computed before the first file is written (the picture
  // too), and the files go into a folder that replaces `out` as a whole.
  const double exposure = auto_exposure(scene, s);
  Image picture;
  if (image) picture = render_solution(scene, s, RenderOptions{});
  try {
    OutputFolder folder(out, "solution.json");
    const std::filesystem::path& dir = folder.path();
    write_solution(dir / "solution.json", s);
    write_ply(dir / "radiosity.ply", scene, s, exposure);
    write_gltf(dir / "radiosity.glb", s, exposure);
    if (image) {
      write_png(dir / "image.png", picture);
      write_exr(dir / "image.exr", picture);
    }
    write_stats(dir / "stats.json", scene, s);
    folder.commit();
  } catch (const InputError&) {
    throw;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(out.string() + ": the result was not written, the folder is as it was (" +
                             e.what() + ")");
  }
}

Image render_solution(const scene::Scene& scene, const pipeline::Solution& s, const RenderOptions& options) {
  raytrace::RayScene rays(scene);
  RadiosityField field(scene, s);
  return render(scene, rays, field, options);
}

scene::Scene load_solution_scene(const pipeline::Solution& s) {
  scene::Scene scene = scene::load_scene(s.scene_path);
  check_scene_matches(scene, s);
  return scene;
}

}  // namespace penumbra::output
