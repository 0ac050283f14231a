// Exact direct illumination by back-projection (after T. Nishita and
// E. Nakamae, "Half-tone representation of 3-D objects illuminated by area
// sources or polyhedron sources", COMPSAC 1983, and G. Drettakis and E. Fiume,
// "A fast shadow algorithm for area light sources using backprojection",
// SIGGRAPH 1994): seen from a point x, every occluder between x and an
// emitter is projected centrally onto the emitter's plane; the projections are
// subtracted from the emitter with an exact 2-D polygon boolean
// (CGAL Boolean_set_operations_2); Lambert's formula integrated over the
// visible part gives the exact unoccluded-part form factor.
#pragma once

#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra::transport {

class ExactDirect {
 public:
  explicit ExactDirect(const scene::Scene& scene);
  ~ExactDirect();
  ExactDirect(const ExactDirect&) = delete;
  ExactDirect& operator=(const ExactDirect&) = delete;

  // Form factor from the differential area at x (unit normal n, lying on face
  // `receiver`, or -1 if on no face) to the part of emitter face `emitter`
  // visible from x. Every face other than the receiver and the emitter can
  // occlude, from either side (DESIGN.md: one-sided polygons block light from
  // behind). Thread-safe.
  double visible_form_factor(const Vec3& x, const Vec3& n, int receiver, int emitter) const;

  // Direct irradiance H (W/m^2 per channel) at x: sum over emitting faces of
  // exitance * visible form factor, plus point lights I cos(theta) / r^2 where
  // the segment to the light is unobstructed (exact segment-polygon tests).
  Rgb irradiance(const Vec3& x, const Vec3& n, int receiver) const;

 private:
  const scene::Scene& scene;
  std::vector<int> emitters;
  struct Impl;
  Impl* impl = nullptr;
};

}  // namespace penumbra::transport
