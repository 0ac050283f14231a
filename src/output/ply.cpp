#include "output/ply.h"

#include <cstdio>
#include <sstream>

#include "output/display_mesh.h"
#include "output/field.h"
#include "util/atomic_file.h"

namespace penumbra::output {

void write_ply(const std::filesystem::path& path, const scene::Scene& scene,
               const pipeline::Solution& s, double exposure) {
  // The vertices and triangles of display_mesh: values jump across degree-0
  // curves, quadratic elements show as four linear triangles each.
  const DisplayMesh d = display_mesh(s);
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\ncomment Penumbra radiosity solution, units W/m^2\n"
      << "comment scene " << s.scene_path << "\n"
      << "element vertex " << d.position.size() << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "property float radiosity_r\nproperty float radiosity_g\nproperty float radiosity_b\n"
      << "element face " << d.triangles.size() << "\n"
      << "property list uchar int vertex_indices\nproperty int source_face\nend_header\n";
  char line[256];
  for (std::size_t v = 0; v < d.position.size(); ++v) {
    const Vec3& p = d.position[v];
    const Rgb& b = d.radiosity[v];
    std::snprintf(line, sizeof line, "%.9g %.9g %.9g %d %d %d %.9g %.9g %.9g\n", p.x, p.y, p.z,
                  to_srgb8(b[0] * exposure), to_srgb8(b[1] * exposure), to_srgb8(b[2] * exposure),
                  b[0], b[1], b[2]);
    out << line;
  }
  for (std::size_t t = 0; t < d.triangles.size(); ++t) {
    const auto& tri = d.triangles[t];
    out << "3 " << tri[0] << " " << tri[1] << " " << tri[2] << " " << d.face[t] << "\n";
  }
  (void)scene;
  write_bytes_atomically(path, out.str());
}

}  // namespace penumbra::output
