// Reflectance 1 and the solve. The reflected radiosities solve
// (I - K) R = e with K_ij = rho_i F_ij >= 0 (docs/architecture.md), and the
// Jacobi and SOR sweeps converge for every start when the spectral radius of
// K is below 1. A row of K sums to rho_i times the part of the light leaving
// x_i that lands on the front of some element, at most 1. By Perron and
// Frobenius the spectral radius reaches 1 exactly when, in some channel,
// there is a set of unknowns that keeps all its light: every one of them
// has reflectance 1 and sends all it reflects onto the others (a closed
// class of the matrix); any unknown from which light can reach an absorber,
// a back side or the outside lowers it below 1. Then (I - K) is singular and
// light inside grows without bound.
//
// The test is on faces: a face of reflectance 1 in channel c drains if
// light from it reaches, directly or through other faces of reflectance 1, a
// face whose reflectance is below 1 there, the back of a face, or nothing
// (the outside). Which faces a face sends light to is found by cosine-
// distributed rays from its points (a fixed count per face, fixed seeds):
// a ray that escapes, or meets the back of a face or a face of lower
// reflectance, is such a path, so a face found to drain does; a face of
// reflectance 1 whose rays all met faces of reflectance 1 that do not drain
// is part of a closed set. Sampling can miss a narrow way out (then a solve
// that would converge, slowly, is refused), never a face of lower
// reflectance where none is seen.
#pragma once

#include <optional>
#include <vector>

#include "raytrace/ray_scene.h"
#include "scene/scene.h"

namespace penumbra::pipeline {

struct ClosedReflectors {
  int channel = 0;         // 0 red, 1 green, 2 blue
  std::vector<int> faces;  // faces of reflectance 1 whose light never leaves them
};

// Rays cast from each face of reflectance 1 (fewer where one drains early).
inline constexpr int kClosureRaysPerFace = 256;

// The faces of reflectance 1 that keep all their light, in the first channel
// that has any; nothing if every such face drains.
std::optional<ClosedReflectors> closed_reflectors(const scene::Scene& scene,
                                                  const raytrace::RayScene& rays);

// Throws InputError naming the first face of a closed set (its source, the
// channel and how many faces), for solve with interreflection.
void refuse_closed_reflectors(const scene::Scene& scene, const raytrace::RayScene& rays);

}  // namespace penumbra::pipeline
