// The solution as a triangle mesh for viewers, shared by the PLY and glTF
// writers: one vertex per DOF (or per element corner), so that values jump
// where the basis does, with the basis's own values at its nodes.
#pragma once

#include <array>
#include <vector>

#include "geometry/vec.h"
#include "pipeline/solution.h"

namespace penumbra::output {

struct DisplayMesh {
  std::vector<Vec3> position;                 // per vertex, world
  std::vector<Rgb> radiosity;                 // per vertex: B, W/m^2
  std::vector<Rgb> irradiance;                // per vertex: H, W/m^2
  std::vector<std::array<int, 3>> triangles;  // counter-clockwise seen from the front
  std::vector<int> face;                      // per triangle: its scene face
};

// Constant elements: three vertices of their own per element, each with the
// element's value (flat). Gouraud and linear: one vertex per DOF, shared by
// the elements of its group and split across degree-0 curves, with the DOF's
// value (Gouraud: the area-weighted mean of its elements, for B as for H).
// Triangle i is element i for these. Quadratic: one vertex per DOF (corners
// and edge midpoints) and four triangles per element, 4 i to 4 i + 3 for
// element i: (corner 0, midpoint 0, midpoint 2), (midpoint 0, corner 1,
// midpoint 1), (midpoint 2, midpoint 1, corner 2) and the middle one
// (midpoint 0, midpoint 1, midpoint 2): viewers interpolate linearly, so
// that shows the P2 function through its nodal values on a twice finer
// linear mesh, the usual way to display P2 results with linear-only tools.
// Every vertex's values are those of b(x) and of the solution's H at its
// node, from that node's side.
DisplayMesh display_mesh(const pipeline::Solution& s);

}  // namespace penumbra::output
