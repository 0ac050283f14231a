// Basis functions on a mesh and evaluation of the radiosity function b(x)
// anywhere on a face (Heckbert 1992, sections 1.3 and 2.3):
//  - constant elements: b is the element's value;
//  - Gouraud elements: constant for the solve, then the element values are
//    averaged to the DOFs of dofs.h (area-weighted, per face, each side of a
//    degree-0 curve on its own) and interpolated linearly inside each
//    element, for display and probing only;
//  - linear (P1) elements: hat functions on the DOFs of dofs.h, solved for
//    with collocation at the DOFs; b is the barycentric blend of the three
//    DOF values of the element, so it is continuous except across degree-0
//    curves, where it may jump;
//  - quadratic (P2) elements: the six Lagrange functions of each element on
//    the P2 DOFs of dofs.h (corners and edge midpoints), solved for the same
//    way; b is a quadratic in each element, continuous except across
//    degree-0 curves.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "basis/dofs.h"
#include "geometry/vec.h"
#include "mesh/mesh.h"

namespace penumbra::basis {

enum class Kind { kConstant, kGouraud, kLinear, kQuadratic };

Kind parse_kind(const std::string& name);  // throws InputError
std::string kind_name(Kind kind);

// Whether the solve has one unknown per DOF (linear, quadratic) or per
// element.
inline bool solves_on_dofs(Kind kind) { return kind == Kind::kLinear || kind == Kind::kQuadratic; }

// The DOFs a kind of basis works on: quadratic_dofs for quadratic,
// linear_dofs otherwise (Gouraud displays through them).
Dofs dofs_for(Kind kind, const mesh::Mesh& mesh, double min_inset = 0);

// The P2 shape functions of a triangle at barycentric coordinates lambda, in
// the node order of Dofs::node: lambda_k (2 lambda_k - 1) at corner k, then
// 4 lambda_k lambda_(k+1) at the midpoint of edge k. They sum to 1; the
// corner ones are negative near the opposite edge's midpoint and integrate
// to zero over the triangle, the midpoint ones to a third of its area.
inline std::array<double, 6> quadratic_shape(const std::array<double, 3>& l) {
  return {l[0] * (2 * l[0] - 1), l[1] * (2 * l[1] - 1), l[2] * (2 * l[2] - 1),
          4 * l[0] * l[1],       4 * l[1] * l[2],       4 * l[2] * l[0]};
}

struct Location {
  int element = -1;
  std::array<double, 3> barycentric{0, 0, 0};
};

// Finds the element of a face containing a point given in face-local
// coordinates (a per-face grid of element bounds). A point outside every
// element (outside the face, or on it within rounding) gets the nearest.
class Locator {
 public:
  Locator(const mesh::Mesh& mesh, std::size_t face_count);
  Location locate(int face, const Vec2& p) const;

 private:
  struct Grid {
    Vec2 lo, hi;
    int nx = 1, ny = 1;
    std::vector<std::vector<int>> cells;
  };
  const mesh::Mesh& mesh;
  std::vector<Grid> grids;
};

// b(x) at a location: the element value (constant: `element_values`), the
// barycentric blend of the element's three DOF values (Gouraud, linear:
// `dof_values`) or the blend of its six by quadratic_shape (quadratic:
// `dof_values`, `dofs` from quadratic_dofs).
Rgb evaluate(Kind kind, const Dofs& dofs,
             const std::vector<Rgb>& element_values, const std::vector<Rgb>& dof_values,
             const Location& at);

}  // namespace penumbra::basis
