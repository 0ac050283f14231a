// b(x) of a solved run at any point of any face, through the run's basis.
#pragma once

#include "basis/basis.h"
#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

class RadiosityField {
 public:
  RadiosityField(const scene::Scene& scene, const pipeline::Solution& solution);
  basis::Location locate(int face, const Vec3& point) const;
  // B at a location, as the basis interpolates it, each channel clamped at
  // 0: radiosity is never negative, but a P2 element whose nodes differ
  // twentyfold (the Cornell ceiling just under the lamp's edge, where the
  // light falls to a thirtieth across a gap) dips below zero between them
  // (docs/PERFORMANCE.md, "The ceiling around the lamp"); the clamped value
  // is nearer the truth wherever the interpolant is below it.
  Rgb radiosity(int face, const Vec3& point) const;
  Rgb radiosity(const basis::Location& at) const;
  // H at a location, interpolated by the basis from its values at the
  // collocation points (per element for constant and Gouraud elements),
  // clamped at 0 the same way.
  Rgb irradiance(const basis::Location& at) const;
  const pipeline::Solution& solution() const { return sol; }

 private:
  const scene::Scene& scene;
  const pipeline::Solution& sol;
  basis::Locator locator;
};

// Exposure that maps the 97th percentile by area of the non-emitting
// elements' radiosity (largest channel; an element's largest over its
// nodes for linear and quadratic elements) to 0.85 of white: the same
// picture however finely the mesh is refined in places.
double auto_exposure(const scene::Scene& scene, const pipeline::Solution& s);
// The tone mapping of every picture (image.png, the PLY's and the glTF's
// colours): radiosity times the exposure is a linear display value,
// clamped to [0, 1] here, then sRGB-encoded to 8 bits by to_srgb8 (which
// clamps the same way).
double display_linear(double exposed);
// Linear value to an 8-bit sRGB code.
unsigned char to_srgb8(double linear);

}  // namespace penumbra::output
