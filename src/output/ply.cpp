#include "output/ply.h"

#include <cstdio>
#include <sstream>

#include "output/field.h"
#include "util/atomic_file.h"

namespace penumbra::output {

void write_ply(const std::filesystem::path& path, const scene::Scene& scene,
               const solve::Solution& s, double exposure) {
  const auto& m = s.mesh;
  // Constant: three vertices per element; Gouraud, linear and quadratic: one
  // vertex per DOF (quadratic: at the corners and edge midpoints), so values
  // jump across degree-0 curves. A quadratic element is written as the four
  // triangles its six nodes make (corner, corner, midpoint triangles and the
  // middle one): viewers interpolate linearly, so that shows the P2 function
  // through its nodal values on a twice finer linear mesh, the usual way to
  // display P2 results with linear-only tools.
  const bool flat = s.options.basis == basis::Kind::kConstant;
  const bool quadratic = s.options.basis == basis::Kind::kQuadratic;
  std::size_t nv = flat ? 3 * m.elements.size() : std::size_t(s.dofs.count());
  std::size_t nf = quadratic ? 4 * m.elements.size() : m.elements.size();
  std::ostringstream out;
  out << "ply\nformat ascii 1.0\ncomment Penumbra radiosity solution, units W/m^2\n"
      << "comment scene " << s.scene_path << "\n"
      << "element vertex " << nv << "\n"
      << "property float x\nproperty float y\nproperty float z\n"
      << "property uchar red\nproperty uchar green\nproperty uchar blue\n"
      << "property float radiosity_r\nproperty float radiosity_g\nproperty float radiosity_b\n"
      << "element face " << nf << "\n"
      << "property list uchar int vertex_indices\nproperty int source_face\nend_header\n";
  char line[256];
  auto vertex = [&](const Vec3& p, const Rgb& b) {
    std::snprintf(line, sizeof line, "%.9g %.9g %.9g %d %d %d %.9g %.9g %.9g\n", p.x, p.y, p.z,
                  to_srgb8(b[0] * exposure), to_srgb8(b[1] * exposure),
                  to_srgb8(b[2] * exposure), b[0], b[1], b[2]);
    out << line;
  };
  if (flat) {
    for (std::size_t e = 0; e < m.elements.size(); ++e)
      for (int k = 0; k < 3; ++k) vertex(m.vertices[m.elements[e].v[k]].position, s.radiosity[e]);
  } else {
    for (int d = 0; d < s.dofs.count(); ++d) vertex(s.dofs.position[d], s.nodal_radiosity[d]);
  }
  for (std::size_t e = 0; e < m.elements.size(); ++e) {
    const auto& el = m.elements[e];
    if (quadratic) {
      // Nodes 0, 1, 2 at the corners, 3 + k at the midpoint of edge k -> k+1;
      // each sub-triangle counter-clockwise as the element.
      const auto& q = s.dofs.node[e];
      const int sub[4][3] = {
          {q[0], q[3], q[5]}, {q[3], q[1], q[4]}, {q[5], q[4], q[2]}, {q[3], q[4], q[5]}};
      for (const auto& t : sub)
        out << "3 " << t[0] << " " << t[1] << " " << t[2] << " " << el.face << "\n";
      continue;
    }
    if (flat)
      out << "3 " << 3 * e << " " << 3 * e + 1 << " " << 3 * e + 2;
    else
      out << "3 " << s.dofs.corner[e][0] << " " << s.dofs.corner[e][1] << " "
          << s.dofs.corner[e][2];
    out << " " << el.face << "\n";
  }
  (void)scene;
  write_bytes_atomically(path, out.str());
}

}  // namespace penumbra::output
