// Hierarchical interreflection transport: the collocation operator
//     G_i = sum_j K_ij R_j = integral of kappa(x_i, y) R(y) v(x_i, y) dy
// (transport.h, higher_order_transport.h) without the dense n x n matrix.
//
// A bounding-volume hierarchy over the mesh elements (per face first, so the
// nodes below a face are planar, then over the faces) carries, for the
// current reflected radiosity R, every node's vector power
//     P_b = sum over its elements e of A_e Rbar_e n_e
// (Rbar_e the element's mean of R in the solution's basis), summed from the
// leaves up (the "pull" of Hanrahan, Salzman and Aupperle 1991). Each
// collocation point x_i (normal n_i) walks the hierarchy once and keeps, as
// a *link*, every node b that is small seen from it (radius at most
// link_tolerance times the distance D to its centroid c_b) and entirely
// facing it: every point of b in front of x_i's plane and x_i in front of
// every element of b. There the kernel is smooth and
//     integral over b of kappa R v dy  ~=  v_ib (n_i . d)(-d . P_b) / (pi D^2),
// d the unit vector from x_i to c_b, exact to first order in b's size and
// exact as a linear function of R (so of P_b) because both cosines are
// positive throughout. v_ib is b's kernel-weighted visible fraction from x_i,
// estimated once with stratified shadow rays on b's elements by area (as many
// as the dense transport spends on a pair of the same unoccluded factor,
// adaptive_strata). A link holds b and the vector v_ib (n_i . d)(-d) /
// (pi D^2): 16 bytes. Elements that cannot be linked (the near field, or
// those a plane crosses) are integrated exactly as the dense transport does
// (Lambert's closed form, kernel moments of linear and quadratic elements,
// the same visibility estimators) into per-row sparse entries.
//
// Where a node's light is faint (its estimated reflected radiosity, from
// the direct term, below the scene's mean) the link ratio widens and its
// rays thin out with its share of the light (contribution weighting,
// hierarchical.cpp; TransportOptions::contribution_weighted).
//
// Points walk the hierarchy independently (rows in parallel, each with its
// own seed, in a fixed order), so the operator does not depend on the thread
// count. The number of links per point grows as log(n) / link_tolerance^2
// (Barnes and Hut 1986), so the storage is O(n log n).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <vector>

#include "basis/dofs.h"
#include "geometry/vec.h"
#include "mesh/mesh.h"
#include "raytrace/ray_scene.h"
#include "scene/scene.h"
#include "transport/transport.h"

namespace penumbra::transport {

class Hierarchy {
 public:
  // One node of the element hierarchy.
  struct Node {
    Bounds3 box;
    Vec3 centroid;          // area-weighted
    double radius = 0;      // of the sphere about `centroid` holding the box
    double area = 0;
    Vec3 vector_area;       // sum of A_e n_e
    int face = -1;          // the face of all its elements, -1 if several
    Vec3 axis;              // normal cone: axis and half-angle (radians)
    double half_angle = 0;
    double sin_half = 0, cos_half = 1;  // of half_angle
    int begin = 0, end = 0;  // its elements: order[begin, end)
    // Inner nodes: its boundary, edges[edge_begin, edge_end) (the elements'
    // edges that no other of its elements shares, directed counter-clockwise
    // seen from the front), for its exact unoccluded factor.
    std::uint32_t edge_begin = 0, edge_end = 0;
    int child[2] = {-1, -1};
  };
  // A planar node (Node::face >= 0): w = v (F / A, grad g), F its exact
  // unoccluded factor (Lambert's contour sum over its boundary), A its area
  // and grad g the gradient of the kernel at its centroid, so that the link
  // gives v (F Rbar + grad g . integral of (y - c) R): exact for constant R,
  // and to first order in the node's size for R that varies; a node of
  // several faces: w = (0, v F (-d) / (-d . A_vec)), its exact factor F
  // shared among its faces as their projected areas towards x, A_vec =
  // sum A_e n_e (exact for constant R, first order in the node's size).
  struct Link {
    std::uint32_t node;
    float w[4];
  };
  struct Entry {
    std::uint32_t column;  // unknown
    float k;
  };

  // The solution's unknowns on the elements: per element `per_element`
  // unknowns (1: constant, 3: P1 corners, 6: P2 nodes) with the weights of
  // the element mean (1; 1/3 each; 0 at P2 corners, 1/3 at midpoints).
  int per_element = 1;
  std::vector<int> element_unknowns;    // elements x per_element
  std::vector<double> element_weights;  // per_element

  std::vector<Node> nodes;
  std::vector<std::array<int, 2>> edges;  // mesh vertex pairs
  std::vector<int> order;            // elements in hierarchy order
  std::vector<double> area_prefix;   // prefix sums of area along `order`
  std::vector<Vec3> element_normal;  // per element (its face's)
  std::vector<double> element_area;
  std::vector<Vec3> element_centroid;
  std::vector<std::vector<Link>> links;     // per row
  std::vector<std::vector<Entry>> entries;  // per row

  // g_i = sum_j K_ij r_j for every row i.
  void gather(const std::vector<Rgb>& r, std::vector<Rgb>& g) const;

  // Per node, for R: the power S_b = sum A_e Rbar_e, its first moment
  // Q_b = sum A_e Rbar_e c_e and the vector power P_b = sum A_e Rbar_e n_e
  // (per channel), summed from the leaves up.
  struct Sums {
    Rgb s;
    std::array<Vec3, 3> q, p;
  };
  std::vector<Sums> node_sums(const std::vector<Rgb>& r) const;
  // One row's gather from its links and near entries.
  Rgb row_value(const std::vector<Link>& row_links, const std::vector<Entry>& row_entries,
                const std::vector<Rgb>& r, const std::vector<Sums>& sums) const;
};

// Builds the hierarchical operator and H_direct at the collocation points:
// element centroids (dofs null: constant and Gouraud elements) or the DOF
// points of linear or quadratic elements (`dofs` from basis::linear_dofs or
// basis::quadratic_dofs). Before building it estimates the memory it will
// take (from the links of a sample of points) and throws OptionError naming
// memory_limit if that exceeds options.memory_limit_bytes.
Transport compute_hierarchical_transport(const scene::Scene& scene, const mesh::Mesh& mesh,
                                         const basis::Dofs* dofs,
                                         const raytrace::RayScene& rays,
                                         const TransportOptions& options);

// The gather G(x) = integral of kappa(x, y) R(y) v(x, y) dy of a solution's
// reflected radiosity R at any surface point x (normal n, on face `face`),
// through the same hierarchy, links and near field as the operator's rows
// (the geometric walk, or contribution weighted given the direct term): what a row of the
// operator would be at that point, applied to R. Its cost per point is a
// row's (the walk), not the mesh's size as a sum over every element is.
class PointGather {
 public:
  // `reflected` per unknown (elements, or the DOFs of `dofs`), kept by
  // reference. With `direct` (H_direct per unknown of the mesh), the walk
  // is weighted by contribution as the operator's rows are (links of faint
  // nodes earlier, their rays fewer); without, the geometric walk.
  PointGather(const scene::Scene& scene, const mesh::Mesh& mesh, const basis::Dofs* dofs,
              const raytrace::RayScene& rays, const TransportOptions& options,
              const std::vector<Rgb>& reflected, const std::vector<Rgb>* direct = nullptr);
  ~PointGather();
  // `row` seeds the point's shadow rays, so the answer does not depend on
  // the thread that computes it. With `distance` (a mesh of constant
  // elements only: its unknowns are its elements), also the harmonic mean
  // distance of what x sees, weighted by visible factor: sum f / sum (f / D)
  // over its links (f the node's visible factor, D the distance to its
  // centroid) and near elements (f their entry, D to the centroid); the
  // scale over which the gathered light changes (Ward, Rubinstein and
  // Clear 1988). Infinite where x sees nothing.
  Rgb gather(const Vec3& x, const Vec3& n, int face, std::uint64_t row,
             double* distance = nullptr) const;
  // The distance from x to the nearest element of another face with a part
  // in front of x's plane (to its bounding box, so never more than the
  // true distance), visible or not: within it, what x sees, occluders
  // included, can change by its own size. Infinite when there is none.
  double clearance(const Vec3& x, const Vec3& n, int face) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl;
};

}  // namespace penumbra::transport
