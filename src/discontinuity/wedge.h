// The wedge of a VE event and its visible critical segments (Heckbert 1992,
// "Discontinuity Meshing for Radiosity", 2.1 and 2.3, figures 3, 7 and 8).
//
// Both kinds of wedge are one family of lines in one plane: the lines through
// a centre C and the points D(s) = D0 + s (D1 - D0), s in [0, 1], of a
// generator segment. A point of the plane is x = C + lambda (D(s) - C).
//   EV (emitter or point-light vertex a, occluder edge): C = a, D = the edge.
//     Light leaves at lambda = 0, grazes the edge at lambda = 1; the wedge is
//     lambda > 1.
//   VE (occluder vertex v, emitter edge): C = v, D = the emitter edge. Light
//     leaves at lambda = 1, grazes v at lambda = 0; the wedge is lambda < 0.
// In both, a face in the open triangle C D0 D1 (0 < lambda < 1) stands
// between the light and the grazed generator and blocks the event on its
// line; on an unblocked line, the critical point is the nearest face point in
// the wedge, the first one light reaches after the generator.
//
// Two linear functions of x carry everything: lambda(x) and mu(x) = lambda s,
// so s = mu / lambda, and for points of a line not through C, 1 / lambda is
// linear in s. The visible-edge pass is then an upper envelope of linear
// pieces over s (the 2-D Weiler-Atherton pass of figure 8, with the list of
// unoccluded intervals kept as breakpoints in s).
#pragma once

#include <cstdint>
#include <utility>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

enum class WedgeKind : std::uint8_t { kEV, kVE };

struct Wedge {
  WedgeKind kind = WedgeKind::kEV;
  Vec3 c, d0, d1;
  // Faces that contain the generator (the occluder faces of the edge or the
  // vertex, the emitter face): their intersection with the plane lies on the
  // generator (lambda = 1) or along a single line of the family, so they
  // neither block nor receive; they are skipped outright.
  std::vector<int> skip_faces;
  // If not empty: the lines of the family that can carry the event, as
  // sorted disjoint intervals of s; the others are treated as blocked. A VE
  // wedge's lines carry it only where the vertex is on the occluder's
  // silhouette seen from D(s).
  std::vector<std::pair<double, double>> allowed;
};

// A critical segment found on a wedge, before it is put in face coordinates.
struct WedgeSegment {
  int face = -1;
  Vec3 a, b;  // on the face's plane, inside the face (up to rounding)
};

struct WedgeTolerances {
  double plane = 0;   // absolute: a vertex this close to the plane is on it
  double length = 0;  // absolute: shorter segments are dropped
};

// The plane of the wedge and the convex regions of it that faces must meet
// to matter, for the spatial query: the blocking triangle C D0 D1 and the
// wedge, cut off beyond the ball (centre, radius) that holds the scene.
// Returns false if the wedge is degenerate (C on the generator's line).
bool wedge_regions(const Wedge& wedge, const Vec3& centre, double radius, Vec3& normal,
                   std::vector<std::vector<Vec3>>& regions);

// The visible critical segments of `wedge` among `faces` (ascending face
// indices, as candidates from the spatial query). Segments on a receiver
// whose front does not see the light on that line are dropped (one-sided
// faces: light reaching a back side is blocked, not received), but such
// faces still hide what is behind them. Appends in order of s.
void wedge_segments(const Wedge& wedge, const scene::Scene& scene, const std::vector<int>& faces,
                    const WedgeTolerances& tolerances, std::vector<WedgeSegment>& out);

}  // namespace penumbra::discontinuity
