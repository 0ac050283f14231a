// A solved run on disk (OUT/solution.json): the scene it came from, the
// options, the mesh and the per-element values, so that probe and render can
// evaluate b(x) without solving again.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>

#include "pipeline/solution.h"

namespace penumbra::output {

void write_solution(const std::filesystem::path& path, const pipeline::Solution& s);
// Throws InputError if the file is missing or not a Penumbra solution.
pipeline::Solution read_solution(const std::filesystem::path& path);

// Throws InputError (naming the scene) unless `scene` is the one `s` was
// solved from: the same face count and, where the solution records it, the
// same scene::content_hash.
void check_scene_matches(const scene::Scene& scene, const pipeline::Solution& s);
// The hash as solution.json writes it: 16 lower-case hexadecimal digits.
std::string scene_hash_text(std::uint64_t hash);

// OUT/stats.json (docs/usage.md): elements, dofs, critical_segments, seconds
// {mesh, transport, solve, total}, peak_rss_bytes, and the solver's figures.
void write_stats(const std::filesystem::path& path, const scene::Scene& scene,
                 const pipeline::Solution& s);

// Peak resident set size of this process so far, in bytes.
std::size_t peak_rss_bytes();

}  // namespace penumbra::output
