#include "solve/solve.h"

#include <tbb/parallel_for.h>

#include <cmath>

#include "util/check.h"

namespace penumbra::solve {
namespace {

// residual_i = e_i + rho_i sum_j F_ij R_j - R_i, per channel.
std::vector<Rgb> residual_vector(const transport::Transport& t, const std::vector<Rgb>& rho,
                                 const std::vector<Rgb>& e, const std::vector<Rgb>& r) {
  const int n = t.n;
  std::vector<Rgb> res;
  transport::gather(t, r, res);
  tbb::parallel_for(0, n, [&](int i) { res[i] = e[i] + rho[i] * res[i] - r[i]; });
  return res;
}

double relative_norm(const std::vector<Rgb>& v, const std::vector<Rgb>& ref) {
  double worst = 0;
  for (int c = 0; c < 3; ++c) {
    double a = 0, b = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      a += v[i][c] * v[i][c];
      b += ref[i][c] * ref[i][c];
    }
    if (b > 0) worst = std::max(worst, std::sqrt(a / b));
    else if (a > 0) worst = INFINITY;
  }
  return worst;
}

}  // namespace

double relative_residual(const transport::Transport& t, const std::vector<Rgb>& rho,
                         const std::vector<Rgb>& e, const std::vector<Rgb>& r) {
  return relative_norm(residual_vector(t, rho, e, r), e);
}

SolveResult solve(const transport::Transport& t, const std::vector<Rgb>& rho,
                  const std::vector<Rgb>& e, const SolveOptions& o) {
  const int n = t.n;
  PENUMBRA_CHECK_EQ(rho.size(), std::size_t(n));
  PENUMBRA_CHECK_EQ(e.size(), std::size_t(n));
  SolveResult result;
  result.reflected = e;  // first bounce as the starting point
  if (!t.has_interreflection() || n == 0) {  // direct only: R = e exactly
    result.converged = true;
    return result;
  }
  std::vector<Rgb>& r = result.reflected;
  if (t.hierarchy) {
    // The hierarchical operator gathers all rows at once (links read the
    // nodes' powers, pulled from the whole of R), so the sweep is Jacobi's
    // with relaxation: R <- (1 - omega) R + omega (e + rho K R), rows in
    // parallel. It converges for omega in (0, 1] since rho K has spectral
    // radius below max rho < 1 (every row of K sums to at most 1).
    PENUMBRA_CHECK(o.method == Method::kSor);
    std::vector<Rgb> g;
    for (int it = 1; it <= o.max_iterations; ++it) {
      transport::gather(t, r, g);
      double num[3] = {0, 0, 0}, den[3] = {0, 0, 0};
      for (int i = 0; i < n; ++i) {
        const Rgb target = e[i] + rho[i] * g[i];
        const Rgb next = r[i] * (1.0 - o.relaxation) + target * o.relaxation;
        for (int c = 0; c < 3; ++c) {
          const double res = target[c] - r[i][c];  // the residual of the iterate before
          num[c] += res * res;
          den[c] += e[i][c] * e[i][c];
        }
        r[i] = next;
      }
      double worst = 0;
      for (int c = 0; c < 3; ++c)
        if (den[c] > 0) worst = std::max(worst, std::sqrt(num[c] / den[c]));
      result.iterations = it;
      result.residual_history.push_back(worst);
      if (worst <= o.tolerance) break;
    }
    result.residual = relative_residual(t, rho, e, r);
    result.converged = result.residual <= o.tolerance;
    return result;
  }
  if (o.method == Method::kSor) {
    // Successive over-relaxation (Golub and Van Loan, "Matrix Computations",
    // 1989, section 10.1): M - K has unit diagonal (F_ii = 0).
    for (int it = 1; it <= o.max_iterations; ++it) {
      for (int i = 0; i < n; ++i) {
        const float* row = &t.dense_matrix[std::size_t(i) * n];
        Rgb g;
        for (int j = 0; j < n; ++j)
          if (row[j] != 0) g += r[j] * double(row[j]);
        Rgb gs = e[i] + rho[i] * g;
        r[i] = r[i] * (1.0 - o.relaxation) + gs * o.relaxation;
      }
      result.iterations = it;
      result.residual = relative_residual(t, rho, e, r);
      result.residual_history.push_back(result.residual);
      if (result.residual <= o.tolerance) {
        result.converged = true;
        break;
      }
    }
    return result;
  }

  // Progressive refinement (Cohen, Chen, Wallace and Greenberg, SIGGRAPH
  // 1988): R starts at e with all of it unshot; shooting j adds
  // rho_i F_ij dR_j to R_i and to the unshot part of every i, and empties j.
  // The invariant R = e + K (R - unshot) makes the true residual K unshot,
  // no larger than |unshot| where K has no negative entries and row sums
  // below 1 (constant and P1 elements); P2 has negative entries, so the
  // converged flag is set from the true residual at the end. The unknown
  // shot next is the one with the largest unshot value times its column's
  // total influence sum_i |F_ij| (absolute: a P2 corner function integrates
  // to zero, and its signed column sum would leave it for last).
  const std::size_t max_shots = std::size_t(o.max_iterations) * std::size_t(n);
  double e_norm2[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) e_norm2[c] += e[i][c] * e[i][c];
  std::vector<Rgb> unshot = e;
  std::vector<double> col_weight(n, 0);
  for (int i = 0; i < n; ++i) {
    const float* row = &t.dense_matrix[std::size_t(i) * n];
    for (int j = 0; j < n; ++j) col_weight[j] += std::abs(row[j]);
  }
  auto current_residual = [&] {
    double worst = 0;
    for (int c = 0; c < 3; ++c) {
      double a = 0;
      for (int i = 0; i < n; ++i) a += unshot[i][c] * unshot[i][c];
      if (e_norm2[c] > 0) worst = std::max(worst, std::sqrt(a / e_norm2[c]));
    }
    return worst;
  };
  for (std::size_t shot = 1; shot <= max_shots; ++shot) {
    int best = -1;
    double best_power = 0;
    for (int j = 0; j < n; ++j) {
      double p = (std::abs(unshot[j][0]) + std::abs(unshot[j][1]) + std::abs(unshot[j][2])) *
                 std::max(col_weight[j], 1e-30);
      if (p > best_power) {
        best_power = p;
        best = j;
      }
    }
    if (best < 0) {
      result.converged = true;
      break;
    }
    Rgb d = unshot[best];
    unshot[best] = Rgb{};
    for (int i = 0; i < n; ++i) {
      float f = t.dense_matrix[std::size_t(i) * n + best];
      if (f == 0) continue;
      Rgb add = rho[i] * d * double(f);
      r[i] += add;
      unshot[i] += add;
    }
    result.iterations = int(std::min<std::size_t>(shot, 2147483647));
    if (shot % std::size_t(n) == 0 || shot < 64 || (shot & 63) == 0) {
      result.residual = current_residual();
      if (shot % std::size_t(n) == 0) result.residual_history.push_back(result.residual);
      if (result.residual <= o.tolerance) {
        result.converged = true;
        break;
      }
    }
  }
  // Report the true residual of the final iterate.
  result.residual = relative_residual(t, rho, e, r);
  result.converged = result.residual <= o.tolerance;
  return result;
}

}  // namespace penumbra::solve
