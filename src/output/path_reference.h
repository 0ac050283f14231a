// An unbiased path-traced reference of the total light at probe points
// (the total light of the `reference` command, docs/usage.md): irradiance H and radiosity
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
// which reflects nothing). H_direct(x) is exact (transport::ExactDirect:
// back-projection of every emitting face, and the point lights), and
// emitters enter the paths only through the direct light at their vertices:
// an emitter's own exitance E is never added at a path vertex, only its
// reflected part rho H. H_indirect is estimated by N paths (Kajiya, "The
// rendering equation", SIGGRAPH 1986): a cosine-weighted direction (density
// cos/pi, so the estimator of the integral is R(y) itself) from x to the
// first hit y1, then from y1 to y2, ...; the path's estimate is
//
//   sum_k T_k H^_direct(y_k),   T_k = prod_{j<=k} rho(y_j) / prod_{j<k} q_j,
//
// where q_j is the Russian-roulette probability of going on past y_j (Arvo
// and Kirk, "Particle transport and image synthesis", SIGGRAPH 1990): 1 at
// y1, the largest channel of rho(y_j) after. Dividing by q keeps the
// estimate unbiased; choosing q as rho's largest channel keeps every channel
// of T_k at most 1. Going on past y1 always: on the Cornell box the light
// that comes back through y1's own interreflection is most of the variance,
// and a roulette at y1 needed more time for a given error
// (docs/PERFORMANCE.md, "The path-traced reference's estimator").
//
// H^_direct(y_k) is an unbiased estimate of the direct light at the vertex
// (next-event estimation), per emitting face e (other than y_k's own, and
// with y_k in front of it):
//  - if e is near (its polygon within sqrt(area of e) of y_k, so that it may
//    fill much of the hemisphere): exact, E_e times the visible form factor
//    (transport::ExactDirect::visible_form_factor);
//  - otherwise one point p uniform on e (by area over its triangulation) and
//    a shadow ray: E_e A_e cos(theta_y) cos(theta_p) / (pi |p - y_k|^2) if
//    nothing blocks the segment (raytrace::RayScene::occluded, the faces of
//    y_k and p ignored), else 0. Far from e that value is at most E_e / pi,
//    so every vertex's estimate is bounded (sampling a nearby emitter
//    instead would give 1 / r^2 without bound: an infinite variance next to
//    an emitter's edge, as in a corner of a room with emitting walls).
// Point lights: I cos(theta) / r^2 if the segment is unblocked (a shadow
// ray). Which way an emitter is treated depends on y_k alone, so the
// estimate is unbiased either way. The back-projection at every vertex
// (VertexDirect::kExact, the estimator before) costs as much as many rays
// per vertex (CGAL booleans at a partly shadowed one), and the shadow ray
// adds little variance per path, so at equal error the sampled vertices
// take far less time (docs/architecture.md, "Path-traced reference";
// docs/PERFORMANCE.md, "The path-traced reference's estimator").
//
// Stratification and batches: the N paths of a point are kBatches
// independent batches of M = N / kBatches paths. Within a batch, path i
// takes its first direction from stratum i of an a x b jittered grid on the
// unit square (a b = M, a the largest divisor of M at most sqrt(M): a k x k
// grid when M = k^2), mapped to the disc by Shirley and Chiu's concentric
// map ("A low distortion map between disk and square", 1997) and lifted to
// the hemisphere (Malley's method): each first direction is still
// cosine-distributed, so every path is unbiased, and the grid takes out the
// part of the variance that follows the first direction. The paths of a
// batch are then not independent, so the standard error comes from the
// spread of the kBatches batch means (independent, with the same
// expectation): SE^2 = sum_b (mean_b - mean)^2 / (B (B - 1)).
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
// with probability at most rho_max^(D-2), so the cap costs nothing in time.
//
// Per point and batch the random numbers come from (seed, point index,
// batch) only, and a batch's paths are traced in order on one thread: the
// result is the same for any thread count. B's standard error is rho times
// H's (E and H_direct(x) are exact).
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

// Independent batches of paths per point, whose spread gives the standard
// error: with 16 the standard error scatters by about 18% at one point, and
// a band of 4 standard errors holds with probability 99.9% (Student's t
// with 15 degrees of freedom).
constexpr int kBatches = 16;

// The direct light at a path vertex (at the probe point it is always exact).
enum class VertexDirect {
  kSampled,  // exact for near emitters, a shadow ray to far ones (default)
  kExact,    // transport::ExactDirect at every vertex: the same mean, dearer
};

struct PathReferenceOptions {
  int paths = 1024;        // per point: a positive multiple of kBatches
  std::uint64_t seed = 1;  // with the point's index, the point's random numbers
  // First directions from a jittered grid per batch; false: independent
  // ones (the same mean; the tests compare the two).
  bool stratified = true;
  VertexDirect vertex_direct = VertexDirect::kSampled;
};

struct PathReferenceRow {
  ProbeResult total;       // H = H_direct + H_indirect, B = E + rho H
  Rgb direct;              // H_direct, exact (as `penumbra reference`)
  Rgb irradiance_se;       // standard error of H per channel
  Rgb radiosity_se;        // rho times irradiance_se
  int paths = 0;           // 0 for a point on no face
  std::uint64_t hits = 0;  // path vertices, each one estimate of the direct light
};

// Throws InputError unless options.paths is a positive multiple of kBatches.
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

// The CSV of the total light's reference: probe_csv's columns, then
// H_se_r,H_se_g,H_se_b,B_se_r,B_se_g,B_se_b,paths.
std::string path_reference_csv(const std::vector<PathReferenceRow>& rows);
void write_path_reference_csv(const std::filesystem::path& path,
                              const std::vector<PathReferenceRow>& rows);

}  // namespace penumbra::output
