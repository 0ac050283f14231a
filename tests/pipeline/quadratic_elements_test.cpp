// Quadratic (P2) elements end to end: the patch test (K = 0 reproduces
// piecewise-quadratic emission exactly, jumps included across degree-0
// curves), the furnace on uniform and discontinuity meshes, and convergence
// of the direct light on the paper's scenes against the exact
// back-projection.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "basis/basis.h"
#include "basis/dofs.h"
#include "scene/scene.h"
#include "pipeline/pipeline.h"
#include "support/patch_test.h"
#include "support/scenes.h"
#include "transport/exact_direct.h"
#include "util/error.h"

namespace penumbra::pipeline {
namespace {

// Emission that is quadratic on each side of the line x = 0.55 and jumps
// across it. Its gradient is below 6.5 in length on the unit square.
double patch(const Vec3& p) {
  const double x = p.x, y = p.y;
  return x < 0.55 ? 1 + 2 * x - 3 * y + x * x - 2 * x * y + 3 * y * y
                  : 4 - x + y - 2 * x * x + x * y + y * y;
}

TEST(QuadraticElements, PatchTestReproducesPiecewiseQuadraticEmissionExactly) {
  scene::Scene s = test::unit_square();
  for (int variant = 0; variant < 4; ++variant) {
    mesh::Mesh mesh = test::patch_mesh(s, variant);
    basis::Dofs dofs = basis::quadratic_dofs(mesh);
    // K = 0: the system is the identity, so the solve must hand back e.
    test::PatchResult r = test::patch_test(s, mesh, dofs, basis::Kind::kQuadratic, patch);
    ASSERT_TRUE(r.converged);
    // Exact up to the collocation inset: a DOF's value is read at a point
    // kInset x (an edge <= 0.25) from its node, where f differs by at most
    // |grad f| (< 6.5) times that, 1.6e-6; the six shape functions blend
    // those errors with weights of absolute sum at most 5/3 (P2's Lebesgue
    // constant), so b is off by below 2.7e-6.
    EXPECT_LT(r.worst, 2.7e-6) << "variant " << variant << ", " << dofs.count() << " DOFs";
  }
}

// B = E / (1 - rho) = 2 at every DOF and everywhere in between. The 0.2%
// bound is the furnace requirement; what is left is the quadrature of the
// kernel moments next to cube edges (row sums of K) and, with the block, the
// ray-sampled visibility.
void expect_furnace(const Solution& sol) {
  ASSERT_TRUE(sol.converged);
  ASSERT_EQ(int(sol.radiosity.size()), sol.dofs.count());
  ASSERT_EQ(sol.dofs.node.size(), sol.mesh.elements.size());  // P2 DOFs
  double worst = 0;
  for (const Rgb& b : sol.radiosity) worst = std::max(worst, std::abs(b[0] - 2.0) / 2.0);
  EXPECT_LT(worst, 0.002) << "largest relative deviation from B = 2 over " << sol.dofs.count()
                          << " DOFs";
  std::printf("furnace: %d DOFs, largest deviation %.2e\n", sol.dofs.count(), worst);
}

TEST(QuadraticElements, FurnaceOnUniformMesh) {
  scene::Scene s = test::furnace_cube(false);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kQuadratic;
  o.max_edge = 1.0 / 4;
  expect_furnace(run(s, o));
}

TEST(QuadraticElements, FurnaceOnDiscontinuityMeshWithBlock) {
  scene::Scene s = test::furnace_cube(true);
  RunOptions o;
  o.basis = basis::Kind::kQuadratic;
  o.mesh = "discontinuity";
  o.max_edge = 1.0 / 3;
  // 64 rays per element pair or link: at the default adaptive rate (4 rays
  // for the smallest factors) the worst of the 1,838 DOFs is ray noise of
  // 0.24% (hierarchical) and 0.27% (dense, whose rays per pair are the
  // same), above the 0.2% furnace bound; with 64 both measured 0.034%.
  o.transport.visibility_samples = 64;
  for (auto kind : {transport::TransportKind::kHierarchical, transport::TransportKind::kDense}) {
    SCOPED_TRACE(kind == transport::TransportKind::kDense ? "dense" : "hierarchical");
    o.transport.kind = kind;
    Solution sol = run(s, o);
    EXPECT_GT(sol.critical.size(), 0u);  // every face emits: the block casts curves
    expect_furnace(sol);
  }
}

// Progressive refinement picks the DOF to shoot by its column sum of K,
// which is near zero or negative for P2 corner functions (they integrate to
// zero): it is refused with an input error rather than left to crawl.
// Progressive refinement ranks DOFs by unshot value times the absolute
// column sum of K: a P2 corner function integrates to zero, so its signed
// column sum is near zero and ranking by it left the corners for last.
TEST(QuadraticElements, ProgressiveSolverAgreesWithSor) {
  scene::Scene s = test::furnace_cube(true);
  RunOptions o;
  o.mesh = "uniform";
  o.basis = basis::Kind::kQuadratic;
  o.max_edge = 1.0 / 3;
  o.transport.kind = transport::TransportKind::kDense;  // progressive shoots columns of K
  Solution sor = run(s, o);
  o.solver.method = solve::Method::kProgressive;
  Solution prog = run(s, o);
  ASSERT_TRUE(sor.converged);
  ASSERT_TRUE(prog.converged);
  // Same system, both stopped at a relative residual of 1e-6: their values
  // differ by about that times the system's conditioning (1 / (1 - rho) = 2).
  double worst = 0;
  for (std::size_t j = 0; j < sor.radiosity.size(); ++j)
    worst = std::max(worst, std::abs(sor.radiosity[j][0] - prog.radiosity[j][0]) / 2.0);
  EXPECT_LT(worst, 1e-5);
  // And it converges in a number of shots of the order of the DOFs, not
  // millions: measured about 12 per DOF on the Cornell box.
  EXPECT_LT(prog.iterations, 100 * prog.dofs.count());
}

// The relative L2 error of a direct-only solution's B - E against rho
// H_direct by back-projection (transport/exact_direct.h), over every element:
// each split into 4 x 4 congruent sub-triangles taken at their centroids,
// none of which is a P2 node (where the error vanishes up to the inset).
// First channel only: the scenes below are grey.
double direct_error(const scene::Scene& scene, const Solution& s) {
  transport::ExactDirect exact(scene);
  const int n = 4;
  double diff = 0, norm = 0;
  for (std::size_t e = 0; e < s.mesh.elements.size(); ++e) {
    const auto& el = s.mesh.elements[e];
    const auto& mat = scene.material_of(el.face);
    const Vec3 a = s.mesh.vertices[el.v[0]].position, b = s.mesh.vertices[el.v[1]].position,
               c = s.mesh.vertices[el.v[2]].position;
    const double w = el.area / (n * n);
    for (int i = 0; i < n; ++i)
      for (int j = 0; i + j < n; ++j)
        for (int up = 0; up < 2; ++up) {
          if (up && i + j + 1 >= n) continue;
          const double u = (i + (up ? 2.0 : 1.0) / 3) / n, v = (j + (up ? 2.0 : 1.0) / 3) / n;
          basis::Location at;
          at.element = int(e);
          at.barycentric = {1 - u - v, u, v};
          const double approx =
              basis::evaluate(s.options.basis, s.dofs, s.radiosity, s.nodal_radiosity, at)[0] -
              mat.exitance[0];
          const Vec3 x = a * (1 - u - v) + b * u + c * v;
          const double ref =
              mat.reflectance[0] * exact.irradiance(x, scene.faces[el.face].normal, el.face)[0];
          diff += w * (approx - ref) * (approx - ref);
          norm += w * ref * ref;
        }
  }
  return std::sqrt(diff / norm);
}

struct Measured {
  double error = 0;
  int dofs = 0;
};

Measured direct_run(const scene::Scene& scene, const std::string& mesh, basis::Kind basis,
                    double max_edge) {
  RunOptions o;
  o.mesh = mesh;
  o.basis = basis;
  o.max_edge = max_edge;
  o.transport.direct_only = true;
  Solution s = run(scene, o);
  Measured m{direct_error(scene, s), unknown_count(s)};
  std::printf("%-13s %-9s h=%-6g dofs=%-6d error=%.3e%%\n", mesh.c_str(),
              basis::kind_name(basis).c_str(), max_edge, m.dofs, 100 * m.error);
  return m;
}

scene::Scene paper_scene(const char* name) {
  return scene::load_scene(std::string(PENUMBRA_SOURCE_DIR) + "/scenes/" + name);
}

// Scene (a), a nearby square light: every shadow boundary is of degree 2
// (C^1, with a jump in the second derivative). On a discontinuity mesh every
// element is on one side of them and P2 interpolates a smooth function, h^3
// in the limit: the error falls by 3.7 and 4.2 per halving from h = 0.5 to
// 0.125, where the elements are as wide as the penumbrae, then by 6.4 and
// 7.3 down to 0.03125 (`penumbra error`, level 2); a uniform mesh straddles
// them and tends to h^2.5 (4.2, 4.3, then 6.5 and 5.8). At the sizes run
// here the aligned mesh is 5.5 to 6.2 times more accurate with P2, and P2 on
// it at h is 9 to 12 times more accurate than P1 on either mesh at h / 2,
// which has about as many DOFs.
TEST(QuadraticElements, DiscontinuityMeshBeatsUniformOnDegreeTwoShadows) {
  const scene::Scene scene = paper_scene("paper_a_square_light.json");
  std::vector<Measured> dq, uq, dl, ul;
  for (double h : {0.5, 0.25, 0.125}) {
    dq.push_back(direct_run(scene, "discontinuity", basis::Kind::kQuadratic, h));
    uq.push_back(direct_run(scene, "uniform", basis::Kind::kQuadratic, h));
    dl.push_back(direct_run(scene, "discontinuity", basis::Kind::kLinear, h));
    ul.push_back(direct_run(scene, "uniform", basis::Kind::kLinear, h));
  }
  for (std::size_t k = 0; k < dq.size(); ++k) {
    // Measured 5.5 to 6.2; 3 leaves room for meshes that differ in detail.
    EXPECT_LT(3 * dq[k].error, uq[k].error) << "size " << k;
    if (k + 1 < dq.size()) {
      // P2 at h against P1 at h / 2 (about as many DOFs): measured 9 to 12
      // times lower; 4 leaves room.
      EXPECT_LT(4 * dq[k].error, dl[k + 1].error) << "size " << k;
      EXPECT_LT(4 * dq[k].error, ul[k + 1].error) << "size " << k;
    }
  }
}

// Scene (b), a small distant light: narrow penumbrae between critical
// curves. Floor, occluder and light are parallel, so the occluder's outline
// seen from a floor point, projected onto the light, moves affinely with the
// point: the visible part of the light is a polygon with affinely moving
// vertices, its area a quadratic between critical curves, and so is the
// irradiance up to the slowly varying cosines and distance over so small a
// light. P2 on the aligned mesh is exact up to that variation (measured 3e-7
// relative at the coarsest size), while P1 cannot follow the quadratic
// across strips far narrower than the max-edge (0.13% at every size) and
// uniform meshes straddle the sharp boundaries (P2: 3.5% to 7.4% at max-edge
// 0.125 to 0.5).
TEST(QuadraticElements, DiscontinuityMeshIsNearlyExactUnderADistantLight) {
  const scene::Scene scene = paper_scene("paper_b_distant_light.json");
  const Measured uq = direct_run(scene, "uniform", basis::Kind::kQuadratic, 0.25);
  for (double h : {0.5, 0.25}) {
    Measured dq = direct_run(scene, "discontinuity", basis::Kind::kQuadratic, h);
    Measured dl = direct_run(scene, "discontinuity", basis::Kind::kLinear, h);
    // The finite distance of the light and the collocation inset: measured
    // 3e-7 and 1.4e-7; 1e-5 bounds both with room.
    EXPECT_LT(dq.error, 1e-5) << "h " << h;
    // Measured 4000 and 9000 times lower than P1 on the same mesh and over
    // 10^5 times lower than P2 on a uniform mesh of about as many DOFs as
    // the finer one; 100 and 1000 leave room.
    EXPECT_LT(100 * dq.error, dl.error) << "h " << h;
    EXPECT_LT(1000 * dq.error, uq.error) << "h " << h;
  }
}

}  // namespace
}  // namespace penumbra::pipeline
