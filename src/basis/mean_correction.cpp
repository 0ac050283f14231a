#include "basis/mean_correction.h"

#include <Eigen/Dense>
#include <Eigen/SparseCore>
#include <algorithm>

#include "util/check.h"

namespace penumbra::basis {
namespace {

using Sparse = Eigen::SparseMatrix<double, Eigen::RowMajor>;
using Triplets = std::vector<Eigen::Triplet<double>>;

// The fewest points a gradient is fitted from (a quadratic has 6
// coefficients), and the largest condition number of the fit's scaled
// design matrix: a patch of nodes nearly on one line (a thin strip of
// layers) would turn the solution's noise into a gradient.
constexpr std::size_t kMinFitPoints = 10;
constexpr int kMaxRings = 4;
constexpr double kMaxFitCondition = 1e3;

Sparse from_triplets(int rows, int cols, const Triplets& t) {
  Sparse s(rows, cols);
  s.setFromTriplets(t.begin(), t.end());
  return s;
}

void sort_unique(std::vector<int>& v) {
  std::sort(v.begin(), v.end());
  v.erase(std::unique(v.begin(), v.end()), v.end());
}

}  // namespace

struct MeanCorrection::Impl {
  Sparse d;
};

MeanCorrection::MeanCorrection(const mesh::Mesh& mesh, const Dofs& dofs)
    : impl(std::make_unique<Impl>()) {
  PENUMBRA_CHECK(dofs.node.empty());  // P1 DOFs
  const int n = dofs.count();
  const int m = int(mesh.elements.size());
  auto local = [&](int dof) {
    return mesh.vertices[std::size_t(dofs.vertex[std::size_t(dof)])].local;
  };
  auto corners = [&](const mesh::Element& el) {
    std::array<Vec2, 3> q;
    for (int k = 0; k < 3; ++k) q[k] = mesh.vertices[std::size_t(el.v[k])].local;
    return q;
  };
  std::vector<std::vector<int>> dof_elements(static_cast<std::size_t>(n));
  std::vector<double> dof_area(std::size_t(n), 0);
  for (int e = 0; e < m; ++e)
    for (int k = 0; k < 3; ++k) {
      const int v = dofs.corner[std::size_t(e)][k];
      dof_elements[std::size_t(v)].push_back(e);
      dof_area[std::size_t(v)] += mesh.elements[std::size_t(e)].area;
    }

  // Gradients at the DOFs, in each face's frame (a DOF and its elements lie
  // on one face): g = G R with G's two rows per DOF. The gradient of the
  // least-squares quadratic through the DOF values of its two rings of
  // neighbours (the DOFs of its elements, and theirs: about 19 on a regular
  // mesh, never across a degree-0 curve, whose sides have their own DOFs),
  // exact for a quadratic radiosity, also at the face's boundary where a
  // mean of element gradients is one-sided. Measured on the empty Cornell
  // box, the fit removes more of the gathered irradiance's bias than that
  // mean (docs/PERFORMANCE.md, "Linear elements carry the mean"). Where the fit
  // is ill-posed (fewer than kMinFitPoints nodes, or nearly collinear) the
  // area-weighted mean of the elements' P1 gradients stands in.
  Triplets gx, gy;
  std::vector<int> patch, grown;
  for (int v = 0; v < n; ++v) {
    // The DOF's rings of neighbours, two at least, more (up to kMaxRings)
    // while they hold fewer than kMinFitPoints nodes (a face's corner).
    patch.assign(1, v);
    for (int ring = 1; ring <= kMaxRings; ++ring) {
      grown.clear();
      for (int u : patch)
        for (int e : dof_elements[std::size_t(u)])
          for (int k = 0; k < 3; ++k) grown.push_back(dofs.corner[std::size_t(e)][k]);
      sort_unique(grown);
      const bool same = grown.size() == patch.size();
      patch.swap(grown);
      if (same || (ring >= 2 && patch.size() >= kMinFitPoints)) break;
    }
    const Vec2 o = local(v);
    double scale = 0;
    for (int u : patch) scale = std::max(scale, length(local(u) - o));
    if (patch.size() >= kMinFitPoints && scale > 0) {
      Eigen::MatrixXd a(Eigen::Index(patch.size()), 6);
      for (std::size_t r = 0; r < patch.size(); ++r) {
        const Vec2 d = (local(patch[r]) - o) * (1.0 / scale);
        a.row(Eigen::Index(r)) << 1, d.x, d.y, d.x * d.x, d.x * d.y, d.y * d.y;
      }
      Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeThinU | Eigen::ComputeThinV);
      const auto& sv = svd.singularValues();
      if (sv(5) > 0 && sv(0) / sv(5) <= kMaxFitCondition) {
        // Rows 1 and 2 of the pseudo-inverse V S^-1 U^T: the linear
        // coefficients, per unit of the scaled coordinates.
        const Eigen::MatrixXd pinv =
            svd.matrixV() * sv.cwiseInverse().asDiagonal() * svd.matrixU().transpose();
        for (std::size_t r = 0; r < patch.size(); ++r) {
          gx.emplace_back(v, patch[r], pinv(1, Eigen::Index(r)) / scale);
          gy.emplace_back(v, patch[r], pinv(2, Eigen::Index(r)) / scale);
        }
        continue;
      }
    }
    for (int e : dof_elements[std::size_t(v)]) {
      const mesh::Element& el = mesh.elements[std::size_t(e)];
      const std::array<Vec2, 3> q = corners(el);
      const double twice_area = cross(q[1] - q[0], q[2] - q[0]);
      const double w = el.area / dof_area[std::size_t(v)];
      for (int k = 0; k < 3; ++k) {
        // grad lambda_k: the opposite edge turned a quarter towards corner k.
        const Vec2 edge = q[(k + 2) % 3] - q[(k + 1) % 3];
        gx.emplace_back(v, dofs.corner[std::size_t(e)][k], -w * edge.y / twice_area);
        gy.emplace_back(v, dofs.corner[std::size_t(e)][k], w * edge.x / twice_area);
      }
    }
  }

  // delta_e = (1/8) sum_k g_(v_k) . (c_e - p_k) = (C_x G_x + C_y G_y) R, and
  // d = W delta with W a DOF's area-weighted mean over its elements.
  Triplets cx, cy, w;
  for (int e = 0; e < m; ++e) {
    const mesh::Element& el = mesh.elements[std::size_t(e)];
    const std::array<Vec2, 3> q = corners(el);
    PENUMBRA_CHECK(cross(q[1] - q[0], q[2] - q[0]) > 0);
    const Vec2 c = (q[0] + q[1] + q[2]) * (1.0 / 3.0);
    for (int k = 0; k < 3; ++k) {
      const int v = dofs.corner[std::size_t(e)][k];
      cx.emplace_back(e, v, (c.x - q[k].x) / 8);
      cy.emplace_back(e, v, (c.y - q[k].y) / 8);
      w.emplace_back(v, e, el.area / dof_area[std::size_t(v)]);
    }
  }
  const Sparse delta = from_triplets(m, n, cx) * from_triplets(n, n, gx) +
                       from_triplets(m, n, cy) * from_triplets(n, n, gy);
  impl->d = from_triplets(n, m, w) * delta;
  impl->d.prune(0.0);
  impl->d.makeCompressed();
}

MeanCorrection::~MeanCorrection() = default;

int MeanCorrection::size() const { return int(impl->d.rows()); }

std::vector<Rgb> MeanCorrection::corrected(const std::vector<Rgb>& r) const {
  PENUMBRA_CHECK_EQ(r.size(), std::size_t(size()));
  std::vector<Rgb> out = r;
  for (int v = 0; v < size(); ++v)
    for (Sparse::InnerIterator it(impl->d, v); it; ++it)
      out[std::size_t(v)] += r[std::size_t(it.col())] * it.value();
  return out;
}

MeanCorrection::Row MeanCorrection::row(int v) const {
  const int begin = impl->d.outerIndexPtr()[v], end = impl->d.outerIndexPtr()[v + 1];
  return {impl->d.innerIndexPtr() + begin, impl->d.valuePtr() + begin, end - begin};
}

}  // namespace penumbra::basis
