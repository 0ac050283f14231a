// The collocation system for constant elements (Heckbert 1992, section 2.4):
// collocation points at element centroids, K_ij = rho_i F_ij with F_ij the
// form factor from collocation point i to element j: Lambert's closed form for
// the unoccluded factor times a ray-traced visible fraction.
//
// Emission reaches the system through the direct term: the irradiance from
// emitting faces and point lights at each collocation point is computed
// accurately (many stratified shadow rays, or exactly by back-projection), and
// the unknowns are the reflected radiosities R, so that
//     (I - K) R = e,   e_i = rho_i H_direct(x_i),   B = E + R.
// Emitters therefore never shine twice: their exitance enters only through
// H_direct, their reflected part R only through K.
#pragma once

#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "util/rng.h"

namespace penumbra::transport {

enum class DirectMode { kSampled, kExact };

struct TransportOptions {
  // Shadow rays per element pair: 0 = adaptive to the pair's form factor
  // (1 to 64, stratified), otherwise this many (rounded up to a square).
  int visibility_samples = 0;
  // Base shadow rays per emitter triangle for the direct term (rounded up to
  // a square of strata): sampled mode only. Strata next to a change of
  // visibility are refined 8 x 8 (adaptive_visible_fraction).
  int direct_samples = 256;
  // Exact back-projection by default: exact, and faster than the 16 x 16
  // sampled estimate on scenes of tens of faces (docs/accuracy.md).
  DirectMode direct = DirectMode::kExact;
  bool direct_only = false;  // skip the matrix: first bounce only
  std::uint64_t seed = 1;
};

struct Transport {
  int n = 0;
  std::vector<float> form_factors;  // n*n row-major F_ij (visibility included)
  std::vector<Rgb> direct;          // H_direct at each collocation point
  std::uint64_t matrix_rays = 0, direct_rays = 0;
  double seconds_matrix = 0, seconds_direct = 0;
  float factor(int i, int j) const { return form_factors[std::size_t(i) * n + j]; }
};

// Number of stratified visibility samples per side for a pair of the given
// unoccluded factor (adaptive mode).
int adaptive_strata(double unoccluded_factor);

// Direct irradiance at a point (x on face `receiver` with unit normal n).
// Sampled: stratified shadow rays on each emitter triangle with the
// kernel-weighted visible fraction; rows are seeded by `seed`.
class DirectLight {
 public:
  DirectLight(const scene::Scene& scene, const raytrace::RayScene& rays,
              const TransportOptions& options);
  ~DirectLight();
  Rgb irradiance(const Vec3& x, const Vec3& n, int receiver, std::uint64_t seed,
                 std::uint64_t* rays_used = nullptr) const;

 private:
  struct Impl;
  Impl* impl;
};

// Visible fraction of a form factor from point x (normal n) to the triangle
// (a, b, c) with normal tn, estimated with `strata` x `strata` stratified
// rays, weighted by the point-to-point kernel so that the result times the
// unoccluded factor estimates the occluded factor.
// x lies on face `face_x`, the triangle on face `face_t`.
double visible_fraction(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n, int face_x,
                        const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& tn, int face_t,
                        int strata, Rng& rng);

// The same, adaptively: `strata` x `strata` jittered samples first; every
// stratum whose visibility differs from a neighbour's (a shadow boundary
// crosses it or passes near) is then resampled with `refine` x `refine`
// jittered sub-strata. Boundaries are resolved at 1/(strata * refine) of the
// triangle; an occluder that falls between all first-pass samples is missed.
double adaptive_visible_fraction(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n,
                                 int face_x, const Vec3& a, const Vec3& b, const Vec3& c,
                                 const Vec3& tn, int face_t, int strata, int refine, Rng& rng,
                                 std::uint64_t* rays_used);

// Builds F and H_direct for a mesh. Rows run in parallel (oneTBB); each row
// has its own seed, so the result does not depend on the thread count.
Transport compute_transport(const scene::Scene& scene, const mesh::Mesh& mesh,
                            const raytrace::RayScene& rays, const TransportOptions& options);

// Face pairs that can exchange light at all (each has a part strictly in
// front of the other): result[fi * m + fj].
std::vector<std::uint8_t> face_pairs_facing(const scene::Scene& scene);

// Face pairs between which some other face could block a segment (conservative):
// result[fi * m + fj].
std::vector<std::uint8_t> face_pairs_maybe_occluded(const scene::Scene& scene);

}  // namespace penumbra::transport
