// The patch test for linear and quadratic elements: with K = 0 the radiosity
// system is the identity, so the solve must hand back the emission, and a
// basis that reproduces the emission's polynomials must return it exactly
// between the collocation points too, jumps included across degree-0 curves.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "basis/basis.h"
#include "basis/dofs.h"
#include "discontinuity/critical.h"
#include "mesh/mesh.h"
#include "scene/scene.h"
#include "solve/solve.h"
#include "support/scenes.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::test {

// Where the patch's emission jumps: the line x = 0.55 of the unit square.
constexpr double kPatchJumpX = 0.55;

// A discontinuity mesh of face 0 of `s` (scenes.h's unit_square) with a
// degree-0 curve along the jump and six further curves of degree 1 and 2 in
// general position, which the basis must not care about; `variant` (0 to 3)
// picks the curves' seed and the element size.
inline mesh::Mesh patch_mesh(const scene::Scene& s, int variant) {
  std::vector<discontinuity::CriticalSegment> segs{
      segment(s, {kPatchJumpX, 0, 0}, {kPatchJumpX, 1, 0}, 0)};
  Rng rng(7 + variant);
  for (int k = 0; k < 6; ++k) {
    Vec3 a{rng.uniform(), rng.uniform(), 0};
    Vec3 b{rng.uniform(), rng.uniform(), 0};
    segs.push_back(segment(s, a, b, 1 + k % 2));
  }
  return mesh::discontinuity_mesh(s, segs, 0.1 + 0.05 * variant);
}

struct PatchResult {
  bool converged = false;
  double worst = 0;  // largest |b - emission| at the sample points
};

// Solves with K = 0 and emission `emission` at the DOFs' collocation points
// (reflectance 0.5, which K = 0 makes irrelevant), then compares the
// solution of basis `kind` with the emission at 2000 random points of the
// unit square off the jump. Nothing is compared when the solve did not
// converge.
inline PatchResult patch_test(const scene::Scene& s, const mesh::Mesh& mesh,
                              const basis::Dofs& dofs, basis::Kind kind,
                              double (*emission)(const Vec3&)) {
  transport::Transport t;
  t.n = dofs.count();
  t.dense_matrix.assign(std::size_t(t.n) * t.n, 0.0f);
  t.direct.assign(t.n, Rgb());
  std::vector<Rgb> rho(t.n, Rgb::all(0.5)), e(t.n);
  for (int j = 0; j < t.n; ++j) e[j] = Rgb::all(emission(dofs.point[j]));
  solve::SolveResult r = solve::solve(t, rho, e, solve::SolveOptions{});
  PatchResult out;
  out.converged = r.converged;
  if (!r.converged) return out;
  basis::Locator locate(mesh, 1);
  Rng rng(99);
  for (int k = 0; k < 2000; ++k) {
    Vec3 p{rng.uniform(), rng.uniform(), 0};
    if (std::abs(p.x - kPatchJumpX) < 1e-9) continue;  // on the jump itself: either side is right
    auto at = locate.locate(0, s.faces[0].frame.to_local(p));
    Rgb b = basis::evaluate(kind, dofs, {}, r.reflected, at);
    out.worst = std::max(out.worst, std::abs(b[0] - emission(p)));
  }
  return out;
}

}  // namespace penumbra::test
