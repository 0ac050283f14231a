// Degrees of freedom of linear (P1, hat-function) elements on a triangle mesh,
// continuous where the radiosity function is and discontinuous where it
// jumps (Heckbert 1992, section 2.3: a basis C^(d-1) across a curve of
// degree d, as far as P1 allows).
//
// A DOF is a mesh vertex seen from one side: the elements around a vertex
// are grouped by walking across their shared edges, except across an edge on
// a degree-0 critical curve; each group is one DOF, with its own value. So an
// interior vertex away from degree-0 curves has one DOF shared by all its
// elements (the function is continuous there), and a vertex on a degree-0
// curve has one DOF per side (the function may jump). Curves of degree 1 and
// 2 do not split: the approximation stays continuous across them. Vertices
// belong to one face (mesh.h), so faces never share DOFs.
//
// The collocation point of a DOF is its vertex, except for a DOF on the face
// boundary or on a degree-0 curve: its point is moved just inside its own
// side, by kInset times the shortest edge at the vertex, towards the centroid
// of the group's element with the widest corner there (so it lies inside that
// element whatever the shape of the group). That keeps the point off the
// curve where the function jumps, and off the line where the face meets a
// neighbour (there the point-to-area kernel degenerates). The DOF value is
// still read as the value at the vertex: the basis is nodal (M = I), which
// the inset perturbs by at most kInset relative.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "mesh/mesh.h"

namespace penumbra::basis {

constexpr double kInset = 1e-6;

struct Dofs {
  std::vector<std::array<int, 3>> corner;  // per element: the DOF of corner k (vertex v[k])
  std::vector<int> vertex;                 // per DOF: its mesh vertex
  std::vector<int> face;                   // per DOF: its face
  std::vector<int> element;                // per DOF: the element its point lies in
  std::vector<Vec3> point;                 // per DOF: collocation point (world)
  std::vector<Vec2> local;                 // per DOF: collocation point (face frame)
  std::vector<double> support_area;        // per DOF: integral of its hat function (area / 3 summed)
  std::vector<std::uint8_t> split;         // per DOF: 1 if its vertex has more than one DOF
  int count() const { return int(vertex.size()); }
};

// Builds the DOFs of P1 elements on a finished mesh (mesh::finish_mesh).
// Deterministic: DOFs are numbered by vertex, then by the lowest element
// index of their group.
Dofs linear_dofs(const mesh::Mesh& mesh);

// Values per DOF from values per element: the area-weighted mean of the
// elements of each DOF's group (the Gouraud display step, which therefore
// keeps the jumps across degree-0 curves).
std::vector<Rgb> dof_averages(const mesh::Mesh& mesh, const Dofs& dofs,
                              const std::vector<Rgb>& element_values);

}  // namespace penumbra::basis
