// Pieces shared by the constant-element transport (transport.cpp) and the
// linear- and quadratic-element transport (higher_order_transport.cpp): the
// point-to-point kernel weight used by every visibility estimate, the per-row
// seeds, the direct term at a set of collocation points, and the assembly of
// the form-factor matrix row by row over the elements a point may see.
// Internal to the transport module.
#pragma once

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "geometry/lambert.h"
#include "geometry/polygon.h"
#include "geometry/sampling.h"
#include "geometry/vec.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "transport/higher_order_transport.h"
#include "transport/transport.h"
#include "util/progress.h"
#include "util/rng.h"

namespace penumbra::transport::detail {

// Weighted visibility samples seen from one point: gathered first, then
// their shadow rays traced together as packets from the point
// (RayScene::occluded_from), their visible weight summed in the order they
// were added, as one ray at a time would. One per thread, reused.
class ShadowSamples {
 public:
  static ShadowSamples& for_this_thread() {
    thread_local ShadowSamples samples;
    samples.clear();
    return samples;
  }
  void clear() {
    y.clear();
    w.clear();
    face.clear();
  }
  void add(const Vec3& point, double weight, int point_face) {
    y.push_back(point);
    w.push_back(weight);
    face.push_back(point_face);
  }
  // Adds to `visible`, one by one, the weights of the samples x (on
  // face_x) sees.
  void add_visible(const raytrace::RayScene& rays, const Vec3& x, int face_x, double& visible) {
    blocked.resize(y.size());
    rays.occluded_from(x, face_x, y.data(), face.data(), y.size(), blocked.data());
    for (std::size_t k = 0; k < y.size(); ++k)
      if (!blocked[k]) visible += w[k];
  }

 private:
  std::vector<Vec3> y;
  std::vector<double> w;
  std::vector<int> face;
  std::vector<std::uint8_t> blocked;
};

// The point-to-point kernel up to the constant 1/pi: cos(theta_x) cos(theta_y)
// / r^2 between x (unit normal n) and y (unit normal tn), each cosine clamped
// at 0 behind its surface. Zero when y = x.
inline double kernel_weight(const Vec3& x, const Vec3& n, const Vec3& y, const Vec3& tn) {
  Vec3 d = y - x;
  double r2 = length_squared(d);
  if (r2 == 0) return 0.0;
  return std::max(0.0, dot(n, d)) * std::max(0.0, -dot(tn, d)) / (r2 * r2);
}

// Calls visit(u, v, y) for strata x strata stratified samples of triangle
// abc, y = square_to_triangle(u, v, a, b, c), u drawn before v in each.
template <class Visit>
void for_each_stratified_sample(int strata, const Vec3& a, const Vec3& b, const Vec3& c, Rng& rng,
                                Visit&& visit) {
  for (int i = 0; i < strata; ++i)
    for (int j = 0; j < strata; ++j) {
      const double u = (i + rng.uniform()) / strata, v = (j + rng.uniform()) / strata;
      visit(u, v, square_to_triangle(u, v, a, b, c));
    }
}

// For a triangle abc (unit normal tn) that crosses x's tangent plane (unit
// normal n) and of whose stratified samples none fell in front of it: a
// point y of the part in front (the mean of that part's corners, inside
// it), at which one shadow ray stands for the part, so that the part's
// light is not taken for hidden for want of a sample (the fraction of no
// sample would be 0). Returns the kernel weight at y, 0 if no part of abc
// lies in front or y has none.
inline double point_in_front(const Vec3& x, const Vec3& n, const Vec3& a, const Vec3& b, const Vec3& c,
                             const Vec3& tn, Vec3& y) {
  const std::vector<Vec3> front = clip_polygon({a, b, c}, x, n);
  if (front.size() < 3) return 0;
  Vec3 sum;
  for (const Vec3& p : front) sum += p;
  y = sum / double(front.size());
  return dot(n, y - x) > 0 ? kernel_weight(x, n, y, tn) : 0.0;
}

// Seeds of matrix row i and of the direct term at collocation point i: a
// function of the row only, so that results do not depend on the thread count.
inline std::uint64_t matrix_row_seed(std::uint64_t seed, int i) {
  return Rng::mix(seed * 0x9E3779B97F4A7C15ULL + std::uint64_t(i));
}
inline std::uint64_t direct_row_seed(std::uint64_t seed, int i) {
  return Rng::mix(seed * 0x100000001b3ULL + std::uint64_t(i));
}

// Seed of the visibility rays of matrix row i towards element j: a function
// of the pair only, so that the dense and the hierarchical transports trace
// the very same rays for the elements they both integrate exactly (each
// such element's values agree to the bit; a row's sums over them may round
// differently) and neither depends on the order in which a row visits its
// elements.
inline std::uint64_t pair_seed(std::uint64_t seed, int i, std::size_t j) {
  return Rng::mix(matrix_row_seed(seed, i) ^ Rng::mix(0xA24BAED4963EE407ULL + std::uint64_t(j)));
}

// The side of the fixed grid of visibility rays that
// TransportOptions::visibility_samples asks for; 0: adaptive_strata of each
// pair's factor.
inline int fixed_strata(const TransportOptions& o) {
  return o.visibility_samples > 0 ? int(std::ceil(std::sqrt(double(o.visibility_samples)))) : 0;
}

// What element j (corners tri, unit normal tn, on face face_t) adds to row
// i (point x, unit normal nx, on face face_x) of either transport, given its
// unoccluded factor f: for constant elements (nodes 1) the factor times its
// visible fraction, for P1 and P2 (nodes 3, 6) its occluded node moments
// (node_moments); `strata` x `strata` rays seeded by the pair, none for
// strata 0.
inline std::array<double, 6> occluded_element_values(const raytrace::RayScene& rays, const Vec3& x,
                                                     const Vec3& nx, int face_x,
                                                     const std::array<Vec3, 3>& tri,
                                                     const Vec3& tn, int face_t, double f,
                                                     int nodes, int strata, std::uint64_t seed,
                                                     int i, std::size_t j) {
  Rng rng(pair_seed(seed, i, j));
  if (nodes > 1) return node_moments(rays, x, nx, face_x, tri, tn, face_t, f, nodes, strata, rng);
  std::array<double, 6> out{};
  out[0] = strata ? f * visible_fraction(rays, x, nx, face_x, tri[0], tri[1], tri[2], tn, face_t,
                                         strata, rng)
                  : f;
  return out;
}

// Collocation points: position and the face each lies on (its normal is the
// face's).
struct CollocationPoints {
  std::vector<Vec3> point;
  std::vector<int> face;
};

// Fills t.direct (one entry per point), t.direct_rays and t.seconds_direct:
// DirectLight at every point, rows in parallel, with a progress line.
void compute_direct_term(const scene::Scene& scene, const raytrace::RayScene& rays,
                         const TransportOptions& options, const CollocationPoints& points,
                         Transport& t);

// What every row of the form-factor matrix consults: which face pairs can
// exchange light at all and which some other face may occlude (m x m tables
// of face_pairs_facing and face_pairs_maybe_occluded), and the fixed side of
// the stratified visibility grid when TransportOptions::visibility_samples
// asks for one (0: adaptive_strata of each pair's factor).
struct MatrixCulling {
  std::size_t faces = 0;
  std::vector<std::uint8_t> facing, maybe_occluded;
  int fixed_strata = 0;

  MatrixCulling(const scene::Scene& s, const TransportOptions& o)
      : faces(s.faces.size()),
        facing(face_pairs_facing(s)),
        maybe_occluded(face_pairs_maybe_occluded(s)),
        fixed_strata(detail::fixed_strata(o)) {}
};

// Calls visit(j, tri, f, strata) for every element j of `mesh` that x (unit
// normal nx, on face face_x) may see: its face and face_x face each other
// and its unoccluded factor f from x is positive. tri holds the element's
// three corners. strata is 0 where nothing can occlude the pair, else the
// side of the grid of visibility rays to trace, whose strata^2 rays are
// added to `rays`.
template <class Visit>
void for_each_seen_element(const MatrixCulling& culling, const mesh::Mesh& mesh, const Vec3& x,
                           const Vec3& nx, int face_x, std::uint64_t& rays, Visit&& visit) {
  std::vector<Vec3> tri(3);
  const std::uint8_t* face_row = &culling.facing[std::size_t(face_x) * culling.faces];
  for (std::size_t j = 0; j < mesh.elements.size(); ++j) {
    const mesh::Element& ej = mesh.elements[j];
    if (!face_row[ej.face]) continue;  // the faces cannot see each other at all
    for (int k = 0; k < 3; ++k) tri[k] = mesh.vertices[ej.v[k]].position;
    double f = point_polygon_form_factor(x, nx, tri);
    if (f <= 0) continue;
    int strata = 0;
    if (culling.maybe_occluded[std::size_t(face_x) * culling.faces + ej.face]) {
      strata = culling.fixed_strata ? culling.fixed_strata : adaptive_strata(f);
      rays += std::uint64_t(strata) * strata;
    }
    visit(j, tri, f, strata);
  }
}

// Fills t.dense_matrix (t.n x t.n, zero first), t.matrix_rays and
// t.seconds_matrix: row(i, out, culling, rays) writes the t.n entries `out`
// of row i, counting the visibility rays it traces in `rays`. Rows run in
// parallel with a progress line; their rays are seeded per element pair
// (pair_seed), so the matrix does not depend on the thread count.
template <class Row>
void compute_matrix(const scene::Scene& s, const TransportOptions& o, Transport& t, Row&& row) {
  using clock = std::chrono::steady_clock;
  auto t0 = clock::now();
  const int n = t.n;
  const MatrixCulling culling(s, o);
  t.dense_matrix.assign(std::size_t(n) * n, 0.0f);
  std::vector<std::uint64_t> used(n, 0);
  Progress progress("form factors", std::size_t(n));
  tbb::parallel_for(0, n, [&](int i) {
    raytrace::set_ray_thread_flags();
    row(i, &t.dense_matrix[std::size_t(i) * n], culling, used[i]);
    progress.advance();
  });
  for (auto u : used) t.matrix_rays += u;
  t.seconds_matrix = std::chrono::duration<double>(clock::now() - t0).count();
}

}  // namespace penumbra::transport::detail
