// The final gather of two passes at a subset of the collocation points,
// interpolated at the rest: an irradiance cache (Ward, Rubinstein and Clear
// 1988) made independent of order and thread count.
//
// A gather at point x_i gives its value H_i and a distance R_i over which
// what x_i sees changes (the pipeline passes the smaller of the harmonic
// mean distance of what it sees and its clearance, the distance to the
// nearest surface in front of it, transport::PointGather). The record is
// trusted within the reach rho_i = a R_i, clamped to [smallest_reach,
// spacing], on its own face and on its side of every discontinuity of
// degree 0 (smooth_regions): over a distance d the light changes by about
// d / R_i of itself, so a is the relative change a record is trusted over.
//
// A point is covered when a record lies on it, or when three or more
// records reach it and span the plane about it (the smaller eigenvalue of
// their weighted offsets' covariance at least (0.05 rho)^2); it then takes
// the value at it of the plane fitted to them by weighted least squares
// (weights rho_i / d_i - 1, Ward's weights less their value at the edge of
// the reach, so that they fall to zero there), which is exact for light
// that changes linearly, clamped per channel to the records' range widened
// by its own width.
//
// The points to gather at are chosen on nested lattices in each region's
// face frame: first, in every cell of side `spacing` that holds points, the
// point nearest the cell's centre; then, in every cell of half the side
// that still holds a point not covered, its uncovered point nearest the
// centre; and so on until every point is covered. After each lattice, two
// records that reach one another's point yet differ by more than twice a
// of the larger (and by more than a thousandth of the records' mean) lie
// on either side of a change no distance saw: each one's reach becomes at
// most half their distance, and the points they no longer cover are
// covered again by the next lattice. Which points are gathered depends on
// the points and the gathers alone, never on an order of work.
#pragma once

#include <cstddef>
#include <functional>
#include <vector>

#include "geometry/vec.h"
#include "mesh/mesh.h"
#include "scene/scene.h"

namespace penumbra {
class Progress;
}

namespace penumbra::pipeline {

struct GatheredPoint {
  Rgb value;
  double distance = 0;  // harmonic mean distance of what the point sees
};

struct GatherCacheStats {
  std::size_t gathers = 0;  // points gathered
  int levels = 0;           // lattices used
};

struct GatherCacheOptions {
  double accuracy = 0.1;      // a > 0
  double spacing = 1;         // the first lattice's side, the largest reach (metres)
  double smallest_reach = 0;  // the smallest reach (metres)
};

// The elements of a mesh in the parts of its faces that no discontinuity
// of degree 0 divides: per element, the lowest element index of its part
// (elements joined across every inner edge whose degree is not 0). A record
// is used only within its own part: across a contact curve the light jumps.
std::vector<int> smooth_regions(const mesh::Mesh& mesh);

// The gather at every point i (x[i] on face[i], in part region[i] of
// smooth_regions) from gathers at some of them (`gather_at(i)`, called
// concurrently).
std::vector<Rgb> cached_gather(const scene::Scene& scene, const std::vector<Vec3>& x,
                               const std::vector<int>& face, const std::vector<int>& region,
                               const GatherCacheOptions& options,
                               const std::function<GatheredPoint(int)>& gather_at,
                               GatherCacheStats& stats, Progress* progress = nullptr);

}  // namespace penumbra::pipeline
