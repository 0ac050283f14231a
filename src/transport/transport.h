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

#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "geometry/vec.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "util/rng.h"

namespace penumbra::basis {
class MeanCorrection;
}

namespace penumbra::transport {

enum class DirectMode { kSampled, kExact };

// How interreflection is computed: the hierarchical operator
// (hierarchical.h, the default) or the dense n x n matrix (the reference the
// tests compare against).
enum class TransportKind { kHierarchical, kDense };

// What a hierarchical operator holds.
struct HierarchyStats {
  std::size_t nodes = 0;         // hierarchy nodes (2 per element, less one)
  std::size_t face_nodes = 0;    // nodes whose elements lie on one face
  std::size_t links = 0;         // point-to-node links
  std::size_t near_entries = 0;  // exact sparse entries of the near field
  std::size_t hidden_nodes = 0;  // nodes dropped, summed over points: one face hid them whole
  std::size_t receiver_groups = 0;  // groups of points that walk the top of the tree together
  std::size_t group_links = 0;      // links a group found free for all its points, summed over groups
  std::size_t group_hidden = 0;     // nodes a group dropped for all its points, summed over groups
  std::size_t bytes = 0;         // memory of nodes, links and entries
  std::size_t estimated_bytes = 0;  // the estimate made before building
  double seconds_links = 0;
};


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
  TransportKind kind = TransportKind::kHierarchical;
  // Hierarchical only: the largest ratio of a node's radius to its distance
  // from a collocation point for a link (hierarchical.h); smaller is more
  // accurate and costs about 1/tolerance^2 more links.
  double link_tolerance = 0.15;
  // Hierarchical only: steer refinement and shadow rays by each node's share
  // of the light, estimated from the direct term (hierarchical_internal.h,
  // contribution_scale); false: by geometry alone, as a baseline for tests
  // and benchmarks.
  bool contribution_weighted = true;
  // Hierarchical only: the points of small planar nodes walk the top of the
  // hierarchy together (receiver_groups.cpp); false: every point walks it
  // alone, as a baseline for tests and benchmarks.
  bool receiver_groups = true;
  // Refuse (InputError) a transport whose estimated memory exceeds this many
  // bytes; 0: three quarters of the machine's physical memory.
  double memory_limit_bytes = 0;
  // Linear elements: the transport gathers R + D R, the curvature the P1
  // chord misses restored (basis/mean_correction.h); false: R itself, the
  // plain P1 collocation.
  bool mean_correction = true;
};

class Hierarchy;

struct Transport {
  int n = 0;
  // Dense transport: the n x n row-major matrix K_ij, visibility included:
  // form factors F_ij for constant elements, occluded kernel moments for P1
  // and P2 (higher_order_transport.h); empty for the hierarchical one.
  std::vector<float> dense_matrix;
  std::shared_ptr<const Hierarchy> hierarchy;  // hierarchical: the operator
  // Hierarchical: gather R + D R (apply_mean_correction); the dense matrix
  // has D folded in instead.
  std::shared_ptr<const basis::MeanCorrection> mean_correction;
  bool mean_corrected = false;  // D is in the operator (either way)
  HierarchyStats hierarchy_stats;
  std::vector<Rgb> direct;          // H_direct at each collocation point
  std::uint64_t matrix_rays = 0, direct_rays = 0;
  double seconds_matrix = 0, seconds_direct = 0;
  float factor(int i, int j) const { return dense_matrix[std::size_t(i) * n + j]; }
  bool has_interreflection() const { return !dense_matrix.empty() || hierarchy != nullptr; }
};

// g_i = sum_j K_ij r_j for every row (dense or hierarchical); zeros if the
// transport is direct only.
void gather(const Transport& t, const std::vector<Rgb>& r, std::vector<Rgb>& g);

// Makes the operator gather R + D R instead of R: the dense matrix becomes
// K (I + D) (about 20 n^2 operations), the hierarchical operator keeps D and
// applies it before each gather. For the P1 DOFs the operator was built on.
void apply_mean_correction(Transport& t, std::shared_ptr<const basis::MeanCorrection> d);

// The memory limit in bytes that options.memory_limit_bytes stands for.
double memory_limit(const TransportOptions& options);

// Bytes a dense transport of n unknowns takes (the float matrix).
double dense_transport_bytes(int n);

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
  std::unique_ptr<Impl> impl;  // not copyable: one owner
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
