// The radiosity field of a solution (output/field.h) against the P2 shape
// functions written out: unchanged where the interpolant is positive,
// clamped at zero where a P2 element dips between nodes of very different
// values.
#include "output/field.h"

#include <gtest/gtest.h>

#include <algorithm>

#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "support/scenes.h"

namespace penumbra {
namespace {

TEST(RadiosityField, QuadraticElementsAreClampedAtZeroWhereTheyDip) {
  const scene::Scene s = test::unit_square();
  pipeline::Solution sol;
  sol.options.basis = basis::Kind::kQuadratic;
  sol.mesh = mesh::uniform_mesh(s, 2.0);  // two triangles
  sol.dofs = basis::quadratic_dofs(sol.mesh);
  ASSERT_EQ(sol.mesh.elements.size(), 2u);
  // One bright corner of element 0, every other node dark but not black:
  // along the edges away from it the P2 interpolant l (2 l - 1) dips to
  // -1/8 of the corner's value, below the others' 0.01.
  sol.nodal_radiosity.assign(std::size_t(sol.dofs.count()), Rgb::all(0.01));
  const int bright = sol.dofs.node[0][0];
  sol.nodal_radiosity[std::size_t(bright)] = Rgb(1, 2, 3);
  sol.radiosity = sol.nodal_radiosity;
  const output::RadiosityField field(s, sol);
  int clamped = 0, kept = 0;
  for (int i = 0; i <= 20; ++i)
    for (int j = 0; i + j <= 20; ++j) {
      basis::Location at;
      at.element = 0;
      at.barycentric = {i / 20.0, j / 20.0, 1 - i / 20.0 - j / 20.0};
      const std::array<double, 6> phi = basis::quadratic_shape(at.barycentric);
      const Rgb b = field.radiosity(at);
      for (int c = 0; c < 3; ++c) {
        double p2 = 0;
        for (int k = 0; k < 6; ++k) p2 += sol.nodal_radiosity[std::size_t(sol.dofs.node[0][k])][c] * phi[k];
        // The same sum in the same order: equal to rounding.
        EXPECT_NEAR(b[c], std::max(p2, 0.0), 1e-15) << i << " " << j;
        (p2 < 0 ? clamped : kept) += 1;
      }
    }
  EXPECT_GT(clamped, 0);  // the dip is there to clamp
  EXPECT_GT(kept, 0);      // and the rest kept as it is
}

}  // namespace
}  // namespace penumbra
