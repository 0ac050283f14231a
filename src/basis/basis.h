// Basis functions on a mesh and evaluation of the radiosity function b(x)
// anywhere on a face (Heckbert 1992, sections 1.3 and 2.3):
//  - constant elements: b is the element's value;
//  - Gouraud elements: constant for the solve, then the element values are
//    averaged to the vertices (area-weighted, per face) and interpolated
//    linearly inside each element, for display and probing only.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "geometry/vec.h"
#include "mesh/mesh.h"

namespace penumbra::basis {

enum class Kind { kConstant, kGouraud };

Kind parse_kind(const std::string& name);  // throws InputError
std::string kind_name(Kind kind);

// Values at the mesh vertices: the area-weighted mean of the elements around
// each vertex (vertices belong to one face, so faces never mix).
std::vector<Rgb> vertex_averages(const mesh::Mesh& mesh, const std::vector<Rgb>& element_values);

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

// b(x) at a location: the element value (constant) or the barycentric blend
// of vertex values (Gouraud).
Rgb evaluate(Kind kind, const mesh::Mesh& mesh, const std::vector<Rgb>& element_values,
             const std::vector<Rgb>& vertex_values, const Location& at);

}  // namespace penumbra::basis
