// Significance of (emitter, occluder) pairs: upper bounds on how much an
// occluder can change the direct irradiance from one emitter anywhere in its
// shadow (the peak bound) and on how much light its shadow can hold in all
// (the power bound), and a reference for the emitter's largest
// contribution. The formulas and why they are bounds: docs/significance.md.
#pragma once

#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::discontinuity {

class FaceBvh;

// The point of `face` nearest to p.
Vec3 closest_point_on_face(const scene::Face& face, const Vec3& p);

// Polygon emitter E (exitance M): irradiances are M times the returned
// factors.
//   Reference: the largest unoccluded point-to-polygon form factor from E to
//   the point of each other face nearest E's centroid (a lower bound on E's
//   largest contribution to any receiver).
//   Pair bound: min(1, A_E / (pi h^2)), h the least height above E's plane of
//   the occluder's part in front of it (an upper bound on the form factor
//   from any point of its shadow to E, hence on what it can take away).
// With `bvh` (over the scene's faces), the same reference found by a
// branch and bound that leaves out the nodes whose every point is too far
// from E to beat the best so far (A_E / (pi d^2) below it): the same value,
// without a look at every face.
double emitter_reference_factor(const scene::Scene& scene, int emitter,
                                const FaceBvh* bvh = nullptr);
double emitter_pair_bound(const scene::Scene& scene, int emitter, int occluder);
//   Power bound, in m^2 (the power over M): min(A_E, A_O, A_E A_O / (pi d^2)),
//   d the distance between the two faces' bounding boxes (at most their
//   distance), an upper bound on the light E sends onto O, hence on the
//   light O's shadow keeps from every receiver together.
double emitter_power_bound(const scene::Scene& scene, int emitter, int occluder);
// The same bound between boxes: for every face inside `box` of area at most
// `area`, at least its own (the formula is monotone in the distance and the
// area, in floating point too), so a node under the threshold holds no face
// above it.
double emitter_power_bound(double emitter_area, const Bounds3& emitter_box, double area,
                           const Bounds3& box);

// Point light at x (intensity I): irradiances are I times the returned
// values, in 1/m^2.
//   Reference: the largest cos(theta) / r^2 at the point of each face nearest
//   the light.
//   Pair bound: 1 / d^2, d the distance from the light to the occluder.
double point_light_reference(const scene::Scene& scene, const Vec3& x,
                             const FaceBvh* bvh = nullptr);  // bvh: as for emitters
double point_light_pair_bound(const scene::Scene& scene, const Vec3& x, int occluder);
//   Power bound, in sr (the power over I): min(2 pi, A_O / d^2), d the
//   distance from the light to the occluder, an upper bound on its solid
//   angle from the light.
double point_light_power_bound(const scene::Scene& scene, const Vec3& x, int occluder);
// The same bound for every face inside `box` of area at most `area`: at
// least each one's.
double point_light_power_bound(const Vec3& x, double area, const Bounds3& box);

}  // namespace penumbra::discontinuity
