// The collocation system for linear (P1, hat-function) and quadratic (P2)
// elements (Heckbert 1992, section 2.4: b(x) = sum_j b_j N_j(x), collocated
// at points x_i):
//     K_ij = integral over the scene of kappa(x_i, y) N_j(y) v(x_i, y) dy,
// kappa = cos(theta_x) cos(theta_y) / (pi r^2), clamped at 0 behind either
// surface, v the visibility and N_j the hat function of DOF j
// (basis/dofs.h). On an element T, N_j is the barycentric coordinate
// lambda_k of the corner k that carries DOF j, so a row of K is assembled
// from the three kernel moments of every element,
//     M_k(x, T) = integral over T of kappa(x, y) lambda_k(y) dy,
// which sum to Lambert's point-to-triangle form factor. For P2 the same holds
// with the six shape functions of basis::quadratic_shape in place of the
// lambda_k (they sum to 1 too, but take negative values). Rows are the DOF
// collocation points (basis::Dofs::point); H_direct is evaluated there. The
// emission and the reflected unknowns enter as for constant elements
// (transport.h).
#pragma once

#include <array>

#include "basis/dofs.h"
#include "transport/transport.h"

namespace penumbra::transport {

// Shape functions per element at most (P2).
constexpr int kMaxNodes = 6;

// Bounds on the subdivision of one triangle for its moments: no sub-triangle
// below depth kMomentMaxDepth (2^-40 of the triangle's size, far below the
// kInset of collocation points, basis/dofs.h), no more than kMomentMaxNodes
// sub-triangles visited. Reaching either makes the remaining sub-triangles
// leaves: the moments stay finite and still sum to the exact factor, only
// their split among the corners is less accurate.
constexpr int kMomentMaxDepth = 40;
constexpr int kMomentMaxNodes = 4096;

// What one moment integration did (for tests and statistics).
struct MomentStats {
  int nodes = 0;         // sub-triangles visited
  int leaves = 0;        // sub-triangles integrated by the point rule
  int max_depth = 0;     // deepest leaf
  bool bounded = false;  // a depth or count bound was reached
};

// The unoccluded kernel moments M_k, k = 0, 1, 2 for the corners a, b, c, of
// the triangle (a, b, c) (counter-clockwise seen from the front, unit normal
// tn) seen from the point x with unit normal n. Their sum is Lambert's form
// factor point_polygon_form_factor(x, n, {a, b, c}) (to rounding): it is the
// exact total, computed in closed form on every sub-triangle; a 7-point
// Gauss rule of the kernel splits each sub-triangle's factor among the
// corners. Sub-triangles are split in four while they are large relative to
// their distance from x, so that triangles touching x (x within kInset of
// their edge) are integrated accurately; depth and count are bounded by
// kMomentMaxDepth and kMomentMaxNodes.
std::array<double, 3> triangle_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                              const Vec3& b, const Vec3& c, const Vec3& tn,
                                              MomentStats* stats = nullptr);

// The same with the triangle's total factor already known (the transport
// loop has it from its culling test).
std::array<double, 3> triangle_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                              const Vec3& b, const Vec3& c, const Vec3& tn,
                                              double factor, MomentStats* stats);

// The six moments of the P2 shape functions of (a, b, c) (basis::
// quadratic_shape: corners a, b, c, then the midpoints of ab, bc, ca), by the
// same subdivision: each leaf's exact factor split by the 7-point rule's
// kernel-weighted means of the shape functions. They sum to the factor; the
// corner moments may be negative (their functions are, near the opposite
// edge).
std::array<double, 6> triangle_quadratic_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                                        const Vec3& b, const Vec3& c,
                                                        const Vec3& tn,
                                                        MomentStats* stats = nullptr);
std::array<double, 6> triangle_quadratic_kernel_moments(const Vec3& x, const Vec3& n, const Vec3& a,
                                                        const Vec3& b, const Vec3& c,
                                                        const Vec3& tn, double factor,
                                                        MomentStats* stats);

// Per-corner visible fractions of the triangle (a, b, c) (face face_t, unit
// normal tn) seen from x (face face_x, unit normal n): with `strata` x
// `strata` stratified shadow rays y on the triangle, fraction k is
// sum(w lambda_k(y) V(y)) / sum(w lambda_k(y)) with w the point-to-point
// kernel, so M_k times fraction k estimates the occluded moment. One set of
// rays serves all three corners. A corner no sample weighs gets the
// triangle's overall fraction; a triangle no sample weighs gets 0 (as
// visible_fraction).
std::array<double, 3> corner_visible_fractions(const raytrace::RayScene& rays, const Vec3& x,
                                               const Vec3& n, int face_x, const Vec3& a,
                                               const Vec3& b, const Vec3& c, const Vec3& tn,
                                               int face_t, int strata, Rng& rng);

// The occluded P2 moments of the triangle (a, b, c) from its unoccluded ones
// `moments` (triangle_quadratic_kernel_moments, summing to its factor F),
// with `strata` x `strata` stratified shadow rays y as
// corner_visible_fractions:
//     moment_k V + F sum(w phi_k (v - V)) / sum(w),   V = sum(w v) / sum(w),
// v(y) the visibility and w the point-to-point kernel. The ratio estimator of
// P1, moment_k sum(w phi_k v) / sum(w phi_k), is ill-conditioned here: the
// corner functions take both signs and integrate to about zero, so its
// denominator may vanish. This one divides only by sum(w) > 0: it is the
// direct estimate F sum(w phi_k v) / sum(w) with the control variate
// moment_k - F sum(w phi_k) / sum(w) (exactly known mean 0, up to the
// estimate of F) of coefficient V. It returns the unoccluded moments exactly
// when every ray is seen and 0 exactly when none is, and the moments sum to
// F V, the overall visible factor. A triangle no sample weighs gets 0.
std::array<double, 6> occluded_quadratic_moments(const raytrace::RayScene& rays, const Vec3& x,
                                                 const Vec3& n, int face_x, const Vec3& a,
                                                 const Vec3& b, const Vec3& c, const Vec3& tn,
                                                 int face_t, const std::array<double, 6>& moments,
                                                 int strata, Rng& rng);

// One element's contribution to a row: the moments of its `nodes` shape
// functions (3: P1, the first three entries; 6: P2) seen from x, given its
// unoccluded factor `factor`, occluded with `strata` x `strata` shadow rays
// (corner_visible_fractions, occluded_quadratic_moments), or not at all for
// strata = 0.
std::array<double, 6> node_moments(const raytrace::RayScene& rays, const Vec3& x, const Vec3& n,
                                   int face_x, const std::array<Vec3, 3>& tri, const Vec3& tn,
                                   int face_t, double factor, int nodes, int strata, Rng& rng);

// Builds K (in Transport::dense_matrix, n = dofs.count(), row-major) and
// H_direct at the DOF collocation points. Visibility as compute_transport:
// face pairs culled by face_pairs_facing and face_pairs_maybe_occluded,
// stratified rays per (row, element) with adaptive_strata of the element's
// unoccluded factor (or options.visibility_samples). Rows run in parallel
// (oneTBB), each with its own seed, so the result does not depend on the
// thread count. options.direct_only leaves dense_matrix empty.
// `dofs` from basis::linear_dofs.
Transport compute_linear_transport(const scene::Scene& scene, const mesh::Mesh& mesh,
                                   const basis::Dofs& dofs, const raytrace::RayScene& rays,
                                   const TransportOptions& options);

// The same for P2 elements, `dofs` from basis::quadratic_dofs: every element
// adds its six node_moments to the columns of its six node DOFs.
Transport compute_quadratic_transport(const scene::Scene& scene, const mesh::Mesh& mesh,
                                      const basis::Dofs& dofs, const raytrace::RayScene& rays,
                                      const TransportOptions& options);

}  // namespace penumbra::transport
