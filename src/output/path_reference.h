// An unbiased path-traced reference of the total light at probe points
// (`penumbra reference SCENE POINTS.csv --total`): irradiance H and radiosity
// B = E + rho H, each with its standard error, from nothing but the scene, so
// that a solution of any mesh and basis can be checked against it.
//
// H is split as the radiosity solver splits it (docs/architecture.md, the
// system that is solved):
//
//   H(x) = H_direct(x) + H_indirect(x),
//   H_indirect(x) = ∫ R(y(x, w)) cos(theta) / pi dw,   R(y) = rho(y) H(y),
//
// over the hemisphere above x, y(x, w) the closest point seen in direction w
// (nothing if the ray leaves the scene or meets the back of a one-sided face,
// which reflects nothing). H_direct is exact at every point where it is
// needed (transport::ExactDirect: back-projection of every emitting face,
// and the point lights), so emitters enter only through it: an emitter's own
// exitance E is never added at a path vertex, only its reflected part
// rho H. H_indirect is estimated by N independent paths (Kajiya, "The
// rendering equation", SIGGRAPH 1986, with next-event estimation
// replaced by the exact direct light): a cosine-weighted direction (density
// cos/pi, so the estimator of the integral is R(y) itself) from x to the
// first hit y1, then from y1 to y2, ...; the path's estimate is
//
//   sum_k T_k H_direct(y_k),   T_k = prod_{j<=k} rho(y_j) / prod_{j<k} q_j,
//
// where q_j = max channel of rho(y_j) is the Russian-roulette probability of
// going on past y_j (Arvo and Kirk, "Particle transport and image
// synthesis", SIGGRAPH 1990). Dividing by q keeps the estimate unbiased;
// choosing q as rho's largest channel keeps every channel of T_k at most 1,
// so no path is worth more than sum_k H_direct(y_k) and the variance stays
// bounded.
//
// The depth cap: a path ends after kMaxPathHits vertices whatever the
// roulette says. The estimate is then unbiased for the first kMaxPathHits
// bounces of interreflected light, and the bounces it leaves out are bounded
// in every channel c by
//
//   rho_c^(D+1) / (1 - rho_c) * max_y H_direct,c(y),   D = kMaxPathHits,
//
// with rho_c the largest reflectance of channel c in the scene (the
// operator that adds one bounce has norm at most rho_c in the maximum norm,
// since the cosine-weighted hemisphere integrates to 1).
// depth_cap_bias_factor gives the factor; scene validation keeps rho < 1, and
// with D = 1024 the factor is below 1e-100 for rho <= 0.79 (every material
// of the Cornell box) and 3.4e-3 for rho = 0.99. The roulette reaches the cap
// with probability at most rho_max^D, so the cap costs nothing in time.
//
// Per point the random numbers come from (seed, point index) only and the
// point's paths are traced in order on one thread: the result is the same
// for any thread count. The standard error is that of the mean of the N path
// estimates, from their sample variance, per channel; B's is rho times H's
// (E and H_direct are exact).
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "output/probe.h"
#include "scene/scene.h"

namespace penumbra::output {

// Vertices after which a path ends even if the roulette would go on.
constexpr int kMaxPathHits = 1024;

struct PathReferenceOptions {
  int paths = 1024;        // independent paths per point, at least 2
  std::uint64_t seed = 1;  // with the point's index, the point's random numbers
};

struct PathReferenceRow {
  ProbeResult total;       // H = H_direct + H_indirect, B = E + rho H
  Rgb direct;              // H_direct, exact (as `penumbra reference`)
  Rgb irradiance_se;       // standard error of H per channel
  Rgb radiosity_se;        // rho times irradiance_se
  int paths = 0;           // 0 for a point on no face
  std::uint64_t hits = 0;  // path vertices, each one exact direct light
};

// Throws InputError when options.paths < 2 (no sample variance).
std::vector<PathReferenceRow> path_reference(const scene::Scene& scene,
                                             const std::vector<ProbePoint>& points,
                                             const PathReferenceOptions& options);

// max over channels c of rho_c^(D+1) / (1 - rho_c), rho_c the largest
// reflectance of channel c in the scene, D = kMaxPathHits: times the largest
// direct irradiance in the scene, a bound on the light the depth cap leaves out.
double depth_cap_bias_factor(const scene::Scene& scene);

// The root mean square over points on a face and channels with H > 0 of
// H's standard error relative to H; 0 if there are none.
double rms_relative_se(const std::vector<PathReferenceRow>& rows);

// The CSV of `reference --total`: probe_csv's columns, then
// H_se_r,H_se_g,H_se_b,B_se_r,B_se_g,B_se_b,paths.
std::string path_reference_csv(const std::vector<PathReferenceRow>& rows);
void write_path_reference_csv(const std::filesystem::path& path,
                              const std::vector<PathReferenceRow>& rows);

}  // namespace penumbra::output
