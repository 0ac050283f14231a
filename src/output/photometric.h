// Photometric quantities from Penumbra's RGB radiometric ones, by Radiance's
// convention (G. J. Ward, "The RADIANCE Lighting Simulation and Rendering
// System", SIGGRAPH 1994; its color.h: WHTEFFICACY 179 lm/W and the
// luminance weights of its RGB primaries 0.265, 0.670, 0.065, as its `rlux`
// and `pcomb` scripts apply them):
//   illuminance E_v [lux]   = 179 (0.265 H_r + 0.670 H_g + 0.065 H_b),  H in W/m^2
//   luminance   L_v [cd/m^2] = 179 (0.265 B_r + 0.670 B_g + 0.065 B_b) / pi,
// B the radiosity in W/m^2 of a Lambertian surface (radiance B / pi per
// channel). 179 lm/W is the efficacy Radiance assigns to its equal-energy
// white over the visible band; the weights are the Y row of its RGB to XYZ
// matrix. docs/usage.md, "Photometric units", is the one place they are
// documented.
#pragma once

#include "geometry/vec.h"

namespace penumbra::output {

inline constexpr double kLuminousEfficacy = 179.0;  // lm/W
inline constexpr double kLuminanceWeights[3] = {0.265, 0.670, 0.065};

// E_v in lux of the RGB irradiance `h` (W/m^2).
inline double illuminance_lux(const Rgb& h) {
  return kLuminousEfficacy *
         (kLuminanceWeights[0] * h[0] + kLuminanceWeights[1] * h[1] + kLuminanceWeights[2] * h[2]);
}

// L_v in cd/m^2 of a Lambertian surface of RGB radiosity `b` (W/m^2).
inline double luminance_cd_m2(const Rgb& b) { return illuminance_lux(b) / kPi; }

}  // namespace penumbra::output
