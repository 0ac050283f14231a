// Form factors of the transport stage against oracles it did not produce:
// Howell's catalog of closed forms, closure of a cube, reciprocity, and the
// unobstructed factor as an upper bound.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include "geometry/lambert.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "support/scenes.h"
#include "transport/transport.h"
#include "util/rng.h"

namespace penumbra::transport {
namespace {

// Area-weighted face-to-face factor F_AB = (1/A_A) sum_{i in A} A_i sum_{j in B} F_ij.
double face_factor(const mesh::Mesh& m, const Transport& t, int a, int b) {
  double num = 0, area = 0;
  for (int i : m.face_elements[a]) {
    area += m.elements[i].area;
    double row = 0;
    for (int j : m.face_elements[b]) row += t.factor(i, j);
    num += m.elements[i].area * row;
  }
  return num / area;
}

struct Solved {
  mesh::Mesh mesh;
  Transport t;
};
Solved transport_of(const scene::Scene& s, double max_edge, TransportOptions o = {}) {
  Solved out;
  out.mesh = mesh::uniform_mesh(s, max_edge);
  raytrace::RayScene rays(s);
  out.t = compute_transport(s, out.mesh, rays, o);
  return out;
}

TEST(FormFactor, ParallelOpposedSquaresMatchHowell) {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  int a = test::add_rect_z(s, 0, 1, 0, 1, 0, true, white);
  int b = test::add_rect_z(s, 0, 1, 0, 1, 1, false, white);
  Solved r = transport_of(s, 1.0 / 16);
  // Howell C-11, side = distance: 0.1998249. The point-to-element factors are
  // exact; what is left is the midpoint rule over the receiver's elements
  // (error O(h^2), about 1e-4 here), well inside the 0.5% asked for.
  EXPECT_NEAR(face_factor(r.mesh, r.t, a, b), 0.1998249, 0.005 * 0.1998249);
  EXPECT_NEAR(face_factor(r.mesh, r.t, b, a), 0.1998249, 0.005 * 0.1998249);
}

TEST(FormFactor, PerpendicularSquaresSharingEdgeMatchHowell) {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  int a = test::add_rect_z(s, 0, 1, 0, 1, 0, true, white, 0);
  // x = 0 plane, facing +x, sharing the edge y in [0,1] at x = z = 0.
  int b = test::add_face(s, {{0, 0, 0}, {0, 1, 0}, {0, 1, 1}, {0, 0, 1}}, white, 0);
  Solved r = transport_of(s, 1.0 / 16);
  // Howell C-14 (equal squares at 90 degrees sharing an edge): 0.2000438.
  // The integrand is singular along the shared edge, but integrably so; the
  // midpoint rule over the receiver converges like h log h: 0.5% at h = 1/16.
  EXPECT_NEAR(face_factor(r.mesh, r.t, a, b), 0.2000438, 0.005 * 0.2000438);
  EXPECT_NEAR(face_factor(r.mesh, r.t, b, a), 0.2000438, 0.005 * 0.2000438);
}

TEST(FormFactor, ClosureOfUnitCube) {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, white, 0);
  Solved r = transport_of(s, 1.0 / 6);
  // Every collocation point sees the other five faces fill its hemisphere:
  // each row sums to 1. The factors are exact closed forms stored as float
  // (7 digits), so 0.5% is a loose bound; we also hold rows to 1e-4.
  for (int i = 0; i < r.t.n; ++i) {
    double sum = 0;
    for (int j = 0; j < r.t.n; ++j) sum += r.t.factor(i, j);
    EXPECT_NEAR(sum, 1.0, 1e-4) << "row " << i;
  }
}

TEST(FormFactor, ReciprocityForSeparatedElementPairs) {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  test::add_box(s, {0, 0, 0}, {1, 1, 1}, true, white, 0);
  const double h = 1.0 / 8;
  Solved r = transport_of(s, h);
  Rng rng(7);
  int checked = 0;
  while (checked < 200) {
    int i = int(rng.uniform() * r.t.n), j = int(rng.uniform() * r.t.n);
    const auto &ei = r.mesh.elements[i], &ej = r.mesh.elements[j];
    if (ei.face == ej.face) continue;
    // Collocation at one point per element makes A_i F_ij a one-point rule
    // of a symmetric double integral, reciprocal only to O((h/d)^2) times
    // the kernel's relative variation over an element. Pairs 5 element sizes
    // apart whose elements see each other well above grazing (cosines above
    // 0.2) are within the 1% asked for; nearer or grazing pairs are not, and
    // that is the quadrature, not a bug.
    Vec3 d = normalize(ej.centroid - ei.centroid);
    if (length(ej.centroid - ei.centroid) < 5 * h) continue;
    if (dot(d, s.faces[ei.face].normal) < 0.2 || -dot(d, s.faces[ej.face].normal) < 0.2) continue;
    double lhs = ei.area * r.t.factor(i, j), rhs = ej.area * r.t.factor(j, i);
    EXPECT_NEAR(lhs, rhs, 0.01 * std::max(lhs, rhs)) << i << " " << j;
    ++checked;
  }
}

TEST(FormFactor, ObstructedNeverAboveUnobstructed) {
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  test::add_rect_z(s, 0, 1, 0, 1, 0, true, white);
  test::add_rect_z(s, 0, 1, 0, 1, 1, false, white);
  // A blocker in between, both sides blocking.
  test::add_rect_z(s, 0.3, 0.7, 0.2, 0.6, 0.5, true, white);
  Solved r = transport_of(s, 1.0 / 6);
  int reduced = 0;
  for (int i = 0; i < r.t.n; ++i) {
    const auto& ei = r.mesh.elements[i];
    for (int j = 0; j < r.t.n; ++j) {
      const auto& ej = r.mesh.elements[j];
      std::vector<Vec3> tri{r.mesh.vertices[ej.v[0]].position, r.mesh.vertices[ej.v[1]].position,
                            r.mesh.vertices[ej.v[2]].position};
      double free = point_polygon_form_factor(ei.centroid, s.faces[ei.face].normal, tri);
      // Stored as float: allow its rounding (6e-8 relative), nothing more.
      EXPECT_LE(r.t.factor(i, j), free * (1 + 1e-6) + 1e-12);
      if (r.t.factor(i, j) < 0.99 * free) ++reduced;
    }
  }
  EXPECT_GT(reduced, 0) << "the blocker should shadow some pairs";
}

TEST(FormFactor, IdenticalForAnyThreadCount) {
  // Rows are seeded by their index, not by the thread that runs them.
  scene::Scene s;
  int white = test::add_material(s, "white", Rgb::all(0.5), Rgb::all(1));
  test::add_rect_z(s, 0, 1, 0, 1, 0, true, white);
  test::add_rect_z(s, 0, 1, 0, 1, 1, false, white);
  test::add_rect_z(s, 0.3, 0.7, 0.2, 0.6, 0.5, true, white);
  mesh::Mesh m = mesh::uniform_mesh(s, 1.0 / 6);
  raytrace::RayScene rays(s);
  Transport a, b;
  {
    tbb::global_control one(tbb::global_control::max_allowed_parallelism, 1);
    a = compute_transport(s, m, rays, {});
  }
  {
    tbb::global_control two(tbb::global_control::max_allowed_parallelism, 2);
    b = compute_transport(s, m, rays, {});
  }
  EXPECT_EQ(a.dense_matrix, b.dense_matrix);
  for (int i = 0; i < a.n; ++i) EXPECT_EQ(a.direct[i], b.direct[i]);
}

}  // namespace
}  // namespace penumbra::transport
