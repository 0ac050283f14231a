// The light a P1 solution carries, corrected to second order.
//
// A linear element's hat functions interpolate the radiosity at its corners,
// and the transport integrates that interpolant: where the radiosity is
// concave across an element (bright in a wall's middle, falling towards its
// edges) the chord lies under it, so each element reflects less than its
// surface does, by about h^2 |f''| / 12, and the loss compounds bounce after
// bounce. Measured on the empty Cornell box, the gathered irradiance of a P1
// solution is low, by less as the elements shrink (constant elements, whose
// centroid value errs the other way by half as much, are far closer):
// docs/PERFORMANCE.md, "Linear elements carry the mean".
//
// The correction recovers the missing curvature from the solution itself.
// With g_v the gradient at a DOF, recovered as the area-weighted mean of the
// P1 gradients of its elements (each side of a degree-0 curve on its own, as
// the DOFs are), the cubic Hermite interpolant along an edge (a, b) rises
// over the chord at its midpoint by (g_a - g_b) . (b - a) / 8, and the mean
// of the three midpoint rises is what a quadratic adds to the P1 mean
// (the mean of a P2 function is the mean of its midpoint values). Summed
// over the edges that is
//     delta_e = (1/8) sum_k g_(v_k) . (c_e - p_k),
// c_e the element's centroid, p_k its corners: zero for a linear function,
// exact for a quadratic one where the recovered gradients are exact. Each
// DOF then takes the area-weighted mean of its elements' delta_e,
//     d_v = sum_(e at v) A_e delta_e / sum_(e at v) A_e,
// which keeps the total: sum_e A_e (mean of d over e) = sum_e A_e delta_e.
// The transport gathers R + d instead of R; the unknowns stay the nodal
// values, so the stored solution, the collocation points and the direct
// light are what they were. d is linear in R: the operator D below, d = D R.
#pragma once

#include <cstddef>
#include <memory>
#include <vector>

#include "basis/dofs.h"
#include "geometry/vec.h"
#include "mesh/mesh.h"

namespace penumbra::basis {

// d = D R over the P1 DOFs of linear_dofs (rows and columns: DOFs), a
// sparse matrix (Eigen's) of about 20 entries a row: a DOF's two rings of
// neighbours.
class MeanCorrection {
 public:
  MeanCorrection(const mesh::Mesh& mesh, const Dofs& dofs);
  ~MeanCorrection();
  MeanCorrection(const MeanCorrection&) = delete;
  MeanCorrection& operator=(const MeanCorrection&) = delete;

  int size() const;
  // R + D R per channel.
  std::vector<Rgb> corrected(const std::vector<Rgb>& r) const;
  // Row v of D: `count` entries (column[k], weight[k]).
  struct Row {
    const int* column;
    const double* weight;
    int count;
  };
  Row row(int v) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl;
};

}  // namespace penumbra::basis
