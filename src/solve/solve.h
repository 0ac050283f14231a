// Solvers for the collocation system (I - K) R = e of transport.h, with
// K_ij = rho_i F_ij, per colour channel.
#pragma once

#include <functional>
#include <vector>

#include "geometry/vec.h"
#include "transport/transport.h"

namespace penumbra::solve {

enum class Method { kSor, kProgressive };

struct SolveOptions {
  Method method = Method::kSor;
  double relaxation = 1.0;     // SOR factor omega in (0, 2); 1 is Gauss-Seidel
  double tolerance = 1e-6;     // relative residual |e + K R - R| / |e| to stop at
  int max_iterations = 10000;  // SOR sweeps (progressive: max shots = this * n)
};

struct SolveResult {
  std::vector<Rgb> reflected;  // R per element
  int iterations = 0;          // SOR sweeps or progressive shots
  double residual = 0;         // final relative residual (max over channels)
  bool converged = false;
  std::vector<double> residual_history;  // per sweep (SOR) or per n shots
};

// rho[i]: reflectance of element i; e[i] = rho_i * H_direct(x_i).
SolveResult solve(const transport::Transport& t, const std::vector<Rgb>& rho,
                  const std::vector<Rgb>& e, const SolveOptions& options);

// Relative residual of a candidate solution (max over channels).
double relative_residual(const transport::Transport& t, const std::vector<Rgb>& rho,
                         const std::vector<Rgb>& e, const std::vector<Rgb>& r);

}  // namespace penumbra::solve
