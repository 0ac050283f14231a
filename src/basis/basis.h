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
//    curves, where it may jump.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "basis/dofs.h"
#include "geometry/vec.h"
#include "mesh/mesh.h"

namespace penumbra::basis {

enum class Kind { kConstant, kGouraud, kLinear };

Kind parse_kind(const std::string& name);  // throws InputError
std::string kind_name(Kind kind);

// Whether the solve has one unknown per DOF (linear) or per element.
inline bool solves_on_dofs(Kind kind) { return kind == Kind::kLinear; }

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

// b(x) at a location: the element value (constant: `element_values`) or the
// barycentric blend of the element's three DOF values (Gouraud, linear:
// `dof_values`).
Rgb evaluate(Kind kind, const Dofs& dofs,
             const std::vector<Rgb>& element_values, const std::vector<Rgb>& dof_values,
             const Location& at);

}  // namespace penumbra::basis
