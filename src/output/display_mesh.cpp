#include "output/display_mesh.h"

#include "basis/dofs.h"

namespace penumbra::output {

DisplayMesh display_mesh(const pipeline::Solution& s) {
  const auto& m = s.mesh;
  DisplayMesh d;
  const bool flat = s.options.basis == basis::Kind::kConstant;
  const bool quadratic = s.options.basis == basis::Kind::kQuadratic;
  if (flat) {
    d.position.reserve(3 * m.elements.size());
    for (std::size_t e = 0; e < m.elements.size(); ++e)
      for (int k = 0; k < 3; ++k) {
        d.position.push_back(m.vertices[m.elements[e].v[k]].position);
        d.radiosity.push_back(s.radiosity[e]);
        d.irradiance.push_back(s.irradiance[e]);
      }
  } else {
    d.position = s.dofs.position;
    d.radiosity = s.nodal_radiosity;
    // H is solved per DOF for linear and quadratic elements; Gouraud's is per
    // element and displayed as its radiosity is.
    d.irradiance = basis::solves_on_dofs(s.options.basis)
                       ? s.irradiance
                       : basis::dof_averages(m, s.dofs, s.irradiance);
  }
  d.triangles.reserve(quadratic ? 4 * m.elements.size() : m.elements.size());
  for (std::size_t e = 0; e < m.elements.size(); ++e) {
    const int face = m.elements[e].face;
    if (quadratic) {
      // Nodes 0, 1, 2 at the corners, 3 + k at the midpoint of edge k -> k+1;
      // each sub-triangle counter-clockwise as the element.
      const auto& q = s.dofs.node[e];
      d.triangles.push_back({q[0], q[3], q[5]});
      d.triangles.push_back({q[3], q[1], q[4]});
      d.triangles.push_back({q[5], q[4], q[2]});
      d.triangles.push_back({q[3], q[4], q[5]});
      d.face.insert(d.face.end(), 4, face);
    } else if (flat) {
      const int v = 3 * int(e);
      d.triangles.push_back({v, v + 1, v + 2});
      d.face.push_back(face);
    } else {
      d.triangles.push_back(s.dofs.corner[e]);
      d.face.push_back(face);
    }
  }
  return d;
}

}  // namespace penumbra::output
