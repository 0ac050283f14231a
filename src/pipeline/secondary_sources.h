// Critical curves of reflected light: the VE and EV events of the faces
// that reflect the most first-bounce light, as if they emitted it.
//
// A surface lit by the lamps is itself a source for the rest of the scene,
// and its outline throws shadows the way an emitter's does: sharp where the
// source is small or the occluder close. The proximity curves
// (discontinuity/contact.h) cover the sharpest case, a face hovering just
// over another. This adds the events of whole reflectors: the `count` faces
// that do not emit whose first-bounce power rho * integral of H_direct is
// largest (exact direct light at the centroids of at least 64 pieces of
// the face)
// are given, in a copy of the scene, an exitance equal to their mean
// first-bounce radiosity, with every real light switched off, and the
// copy's critical curves (VE and EV only: no EEE, no contact curves, which
// are the primary pass's) join the primary ones. The significance
// (CriticalOptions::significance) culls their (source, occluder) pairs by
// that exitance as it culls the lamps'. Their
// segments name the reflector as their emitter, which is how stats.json
// counts them (`secondary_segments`).
//
// Measured on the Cornell box (docs/PERFORMANCE.md, "Shadows of reflected
// light"): the strongest reflectors' events (the back wall's, the
// floor's) do not pay there, their shadows being as soft as 0.55 m sources
// make them; off by default.
#pragma once

#include <vector>

#include "discontinuity/critical.h"
#include "scene/scene.h"

namespace penumbra::pipeline {

struct SecondarySource {
  int face = -1;
  Rgb radiosity;  // the mean first-bounce radiosity rho * H_direct, W/m^2
  double power = 0;  // its power summed over channels, W
};

// The `count` strongest reflectors, strongest first (fewer if fewer faces
// reflect any direct light).
std::vector<SecondarySource> strongest_reflectors(const scene::Scene& scene, int count);

// Their critical segments, sorted by face, in the order critical_segments
// gives them for the scene with those faces emitting. `options.eee` and
// `options.contact` are ignored (off); stats, if given, get the pass's
// wedges and pairs added.
std::vector<discontinuity::CriticalSegment> secondary_segments(
    const scene::Scene& scene, const std::vector<SecondarySource>& sources,
    const discontinuity::CriticalOptions& options, discontinuity::CriticalStats* stats);

// The lights' critical segments (discontinuity::critical_segments), then
// with count > 0 those of the `count` strongest reflectors, all sorted by
// face (the lights' first on each); `sources` (if given) gets the
// reflectors. What solve and lines mesh.
std::vector<discontinuity::CriticalSegment> critical_segments_with_reflectors(
    const scene::Scene& scene, const discontinuity::CriticalOptions& options, int count,
    discontinuity::CriticalStats* stats, std::vector<SecondarySource>* sources);

}  // namespace penumbra::pipeline
