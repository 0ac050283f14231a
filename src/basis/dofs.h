// Degrees of freedom of linear (P1, hat-function) and quadratic (P2) elements
// on a triangle mesh, continuous where the radiosity function is and
// discontinuous where it jumps (Heckbert 1992, section 2.3: a basis C^(d-1)
// across a curve of degree d, as far as P1 and P2 allow: both are C^0 across
// every element edge, so across curves of degree 1 they meet the rule and
// across curves of degree 2 they stay continuous without being C^1).
//
// A vertex DOF is a mesh vertex seen from one side: the elements around a
// vertex are grouped by walking across their shared edges, except across an
// edge on a degree-0 critical curve; each group is one DOF, with its own
// value. So an interior vertex away from degree-0 curves has one DOF shared
// by all its elements (the function is continuous there), and a vertex on a
// degree-0 curve has one DOF per side (the function may jump). Curves of
// degree 1 and 2 do not split: the approximation stays continuous across
// them. Except at a vertex where a curve of degree 1 or 2 ends on a degree-0
// curve (rather than crossing it): there every element has its own DOF. That is where an occluder's
// edge stands on the face (the vertical edge of a box on the floor): its EV
// wedges and its faces' planes all pass through the foot, so their curves
// fan out from it, and the light, nearly constant along each ray from the
// foot, changes from ray to ray; its limit at the foot depends on the
// direction it is approached from, and one shared value is wrong for all
// elements but one (on the Cornell box, a floor point 6 mm from the tall
// block's back corner came out 43 times too bright with linear elements).
// Where such a meeting is only a shadow edge ending on a contact line, the
// function is continuous and the split DOFs take the same values.
// Vertices belong to one face (mesh.h), so faces never share DOFs.
//
// P2 adds one DOF per element edge, at its midpoint: shared by the two
// elements of an interior edge, except on a degree-0 curve, where each side
// has its own; the midpoint of a face boundary edge belongs to its one
// element.
//
// The collocation point of a DOF is its node (vertex or edge midpoint),
// except for a DOF on the face boundary or on a degree-0 curve: its point is
// moved just inside its own side. A vertex DOF moves by kInset times the
// shortest edge at the vertex, towards the centroid of the group's element
// with the widest corner there (so it lies inside that element whatever the
// shape of the group); a midpoint DOF moves by kInset times its edge's
// length towards the centroid of its element. That keeps the point off the
// curve where the function jumps, and off the line where the face meets a
// neighbour (there the point-to-area kernel degenerates). The inset is at
// least `min_inset` (absolute, metres) off the curve or boundary edges at the
// node (more along the move where it leaves them at an angle), so that shadow rays leaving the point
// cannot start beyond a face that touches the node (a box standing on the
// floor: the ray tracer skips the first stretch of every segment, and float
// ray origins round at about 1e-7 of the coordinates); the pipeline passes
// ten times the ray tracer's skip (inset_for_rays). It is never more than
// half the way to the centroid it moves towards, so the point stays inside
// that element (on the segment from a point of its boundary to its centroid)
// however short the node's edges: a cap at a tenth of the shortest edge, as
// before, left nodes next to edges under ten insets closer to the curve than
// min_inset (a vertex on a contact curve next to a 0.44 mm edge came out
// 44 um off it, under the 62 um the ray tracer needs). The DOF value is
// still read as the value at the node: the basis is nodal (M = I), which the
// inset perturbs by the function's change over the inset distance.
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
  // Per element, P2 only (empty for P1): the DOFs of its six nodes, corners
  // 0, 1, 2 (as `corner`) then the midpoints of edges k = v[k] -> v[k+1].
  std::vector<std::array<int, 6>> node;
  std::vector<int> vertex;     // per DOF: its mesh vertex (-1: an edge midpoint)
  std::vector<int> face;       // per DOF: its face
  std::vector<int> element;    // per DOF: the element its point lies in
  std::vector<Vec3> position;  // per DOF: its node, vertex or edge midpoint (world)
  std::vector<Vec3> point;     // per DOF: collocation point (world)
  std::vector<Vec2> local;     // per DOF: collocation point (face frame)
  // Per DOF: the integral of its basis function, summed over its elements
  // (P1: area / 3 per element; P2: 0 at corners, area / 3 at midpoints).
  std::vector<double> support_area;
  std::vector<std::uint8_t> split;  // per DOF: 1 if its node has more than one DOF
  int count() const { return int(vertex.size()); }
  // Nodes per element: 3 (P1) or 6 (P2).
  int nodes_per_element() const { return node.empty() ? 3 : 6; }
  // The DOF of node k of element e (k < nodes_per_element()).
  int dof_of(std::size_t e, int k) const { return node.empty() ? corner[e][k] : node[e][k]; }
};

// Builds the DOFs of P1 elements on a finished mesh (mesh::finish_mesh).
// Deterministic: DOFs are numbered by vertex, then by the lowest element
// index of their group.
Dofs linear_dofs(const mesh::Mesh& mesh, double min_inset = 0);

// Builds the DOFs of P2 elements: the vertex DOFs of linear_dofs, numbered
// as there (so `corner` is the same), then one DOF per edge midpoint and
// side, numbered by the lowest element index that has it and that element's
// edge order.
Dofs quadratic_dofs(const mesh::Mesh& mesh, double min_inset = 0);

// The inset distance for a node whose nearest edge has length `edge`,
// moving towards a point `reach` away (its element's centroid).
inline double inset_distance(double edge, double min_inset, double reach) {
  double d = kInset * edge;
  if (d < min_inset) d = min_inset;
  if (d > 0.5 * reach) d = 0.5 * reach;
  return d;
}

// Values per vertex DOF from values per element (P1 DOFs): the area-weighted
// mean of the elements of each DOF's group (the Gouraud display step, which therefore
// keeps the jumps across degree-0 curves).
std::vector<Rgb> dof_averages(const mesh::Mesh& mesh, const Dofs& dofs,
                              const std::vector<Rgb>& element_values);

}  // namespace penumbra::basis
