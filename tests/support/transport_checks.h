// Checks that linear (P1) and quadratic (P2) transport share, written once
// over the basis: the DOFs of a mesh and the transport that assembles their
// matrix are passed in (basis::linear_dofs and compute_linear_transport, or
// the quadratic pair).
#pragma once

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "support/kernel_oracle.h"
#include "support/scenes.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::test {

using DofsOf = basis::Dofs (*)(const mesh::Mesh& mesh, double min_inset);
using NodalTransport = transport::Transport (*)(const scene::Scene& scene, const mesh::Mesh& mesh,
                                                const basis::Dofs& dofs,
                                                const raytrace::RayScene& rays,
                                                const transport::TransportOptions& options);

// Rows are seeded by their index, not by the thread that runs them: the
// shadow case with its triangle emitting, one thread against two, agrees to
// the bit in the matrix, its ray count and the sampled direct term.
inline void expect_identical_for_any_thread_count(DofsOf dofs_of, NodalTransport compute) {
  ShadowCase sc;
  int light = add_material(sc.s, "light", Rgb::all(0), Rgb::all(5));
  sc.s.faces[sc.tri].material = light;
  mesh::Mesh m = mesh::uniform_mesh(sc.s, 0.5);
  basis::Dofs dofs = dofs_of(m, 0);
  raytrace::RayScene rays(sc.s);
  transport::TransportOptions o;
  o.direct = transport::DirectMode::kSampled;
  transport::Transport a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = compute(sc.s, m, dofs, rays, o);
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = compute(sc.s, m, dofs, rays, o);
  }
  EXPECT_EQ(a.dense_matrix, b.dense_matrix);
  EXPECT_EQ(a.matrix_rays, b.matrix_rays);
  EXPECT_GT(a.matrix_rays, 0u);
  for (int i = 0; i < a.n; ++i) EXPECT_EQ(a.direct[i], b.direct[i]);
}

// The whole assembly past the shadow case's blocker: for four floor DOFs
// near its point, sum over the triangle's DOFs of K_ij q(node_j), for each
// of the N quantities q_of gives (polynomials the basis reproduces on the
// triangle's plane z = 1), is the integral of the occluded kernel times q,
// the mean of q at the point a cosine ray hits on the triangle, counting
// misses as 0. The oracle traces cosine rays against the analytic blocker
// and triangle; the transport's own noise is measured over 24 seeds.
template <std::size_t N>
void expect_shadowed_rows_match_monte_carlo(DofsOf dofs_of, NodalTransport compute,
                                            std::array<double, N> (*q_of)(const Vec3&)) {
  ShadowCase sc;
  mesh::Mesh m = mesh::uniform_mesh(sc.s, 0.5);
  basis::Dofs dofs = dofs_of(m, 0);
  raytrace::RayScene rays(sc.s);
  std::vector<int> rows;
  for (int i = 0; i < dofs.count() && rows.size() < 4; ++i)
    if (dofs.face[i] == sc.floor && length(dofs.point[i] - sc.x) < 0.8) rows.push_back(i);
  ASSERT_EQ(rows.size(), 4u);
  const int seeds = 24;
  // Per row and quantity: summed and squared over seeds.
  std::vector<std::array<double, N>> sum(rows.size()), sum2(rows.size());
  for (int seed = 1; seed <= seeds; ++seed) {
    transport::TransportOptions o;
    o.seed = std::uint64_t(seed);
    transport::Transport t = compute(sc.s, m, dofs, rays, o);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      std::array<double, N> q{};
      for (int j = 0; j < t.n; ++j) {
        if (dofs.face[j] != sc.tri) continue;
        double k = t.factor(rows[r], j);
        std::array<double, N> qj = q_of(dofs.position[j]);
        for (std::size_t c = 0; c < N; ++c) q[c] += k * qj[c];
      }
      for (std::size_t c = 0; c < N; ++c) {
        sum[r][c] += q[c];
        sum2[r][c] += q[c] * q[c];
      }
    }
  }
  const Vec3 tn = sc.s.faces[sc.tri].normal;
  Rng rng(21);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const Vec3 x = dofs.point[rows[r]];
    ShadowCase from = sc;
    from.x = x;
    const int samples = 400000;
    std::array<double, N> mc{}, mc2{};
    for (int k = 0; k < samples; ++k) {
      Vec3 d = cosine_direction(sc.n, rng);
      Vec3 y = x + d * ((1 - x.z) / d.z);  // on the triangle's plane z = 1
      double l1 = dot(cross(sc.c - y, sc.a - y), tn), l2 = dot(cross(sc.a - y, sc.b - y), tn),
             l0 = dot(cross(sc.b - y, sc.c - y), tn);
      if (l0 < 0 || l1 < 0 || l2 < 0 || from.blocked(y)) continue;
      std::array<double, N> q = q_of(y);
      for (std::size_t c = 0; c < N; ++c) {
        mc[c] += q[c];
        mc2[c] += q[c] * q[c];
      }
    }
    for (std::size_t c = 0; c < N; ++c) {
      double lib = sum[r][c] / seeds;
      double lib_se = std::sqrt(std::max(0.0, sum2[r][c] / seeds - lib * lib) / (seeds - 1));
      double oracle = mc[c] / samples;
      double oracle_se = std::sqrt(std::max(0.0, mc2[c] / samples - oracle * oracle) / samples);
      // Four standard errors of the difference (4 N comparisons: 12 for P1,
      // 24 for P2). The float storage of K (1e-7) and the moments' splitting
      // error (1e-5 of a factor of about 0.2) are far below the 1e-3 noise.
      EXPECT_NEAR(lib, oracle, 4 * std::sqrt(lib_se * lib_se + oracle_se * oracle_se))
          << "row " << rows[r] << " quantity " << c << " se " << lib_se << " / " << oracle_se;
      if (c == 0) {
        EXPECT_GT(oracle, 0.02) << "the row should see part of the triangle";
      }
    }
  }
}

}  // namespace penumbra::test
