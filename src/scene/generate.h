// A deterministic generator of furnished office interiors of N faces from a
// seed S (GenerateOptions; the `generate` command, docs/usage.md). An office floor of rooms
// on a grid, with walls, partitions with door gaps, floors, ceilings, ceiling
// luminaires, windows in every outer wall, a distant sun outside one facade,
// and furniture (desks, chairs, laptops, bookcases with books, leaning
// boards) turned by arbitrary angles about the vertical, some of it tilted.
// docs/scene-format.md "Generated interiors" describes the scene.
//
// The output depends on (N, seed) only, bit for bit on every machine: the
// randomness is the project's Rng (integer arithmetic), angles come from a
// rational parametrization of the circle (no sin/cos, whose last bits differ
// between C libraries), only +, -, *, / and sqrt are used (correctly rounded
// by IEEE 754; generate.cpp and interior_*.cpp are compiled without FMA
// contraction), and every coordinate is written as a whole number of
// micrometres.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <string>

namespace penumbra::scene {

// How the polygons are written: inline in the JSON file ("polygons"), or in
// an OBJ file (with its MTL) beside it that the JSON includes with "obj".
enum class GeneratedFormat { kInline, kObj };

// The range of GenerateOptions::faces the generator accepts: below the minimum the shell of
// one room alone overshoots the target; above the maximum the inline JSON
// would pass a gigabyte.
constexpr std::size_t kMinGeneratedFaces = 200;
constexpr std::size_t kMaxGeneratedFaces = 5'000'000;

struct GenerateOptions {
  std::size_t faces = 10'000;  // target face count of the loaded scene
  std::uint64_t seed = 1;
  GeneratedFormat format = GeneratedFormat::kObj;
};

// What was generated. `faces` is the number of polygons written; nothing in
// a generated scene merges, so it is also the loaded scene's face count.
struct GenerateStats {
  std::size_t faces = 0;
  int rooms_x = 0, rooms_z = 0;
  std::size_t doors = 0, windows = 0, luminaires = 0;
  std::size_t desks = 0, chairs = 0, laptops = 0, bookcases = 0, books = 0, boards = 0;
  std::size_t emitters = 0;  // luminaire faces and the sun
  double ceiling_height = 0;
};

struct GeneratedInterior {
  std::string json;      // the scene file
  std::string obj, mtl;  // the included OBJ and its MTL (kObj only)
  GenerateStats stats;
};

// Generates the scene text. `obj_stem` names the OBJ and MTL files (without
// extension, beside the JSON) that the JSON and OBJ refer to (kObj only).
// Throws InputError if options.faces is outside [kMinGeneratedFaces,
// kMaxGeneratedFaces].
GeneratedInterior generate_interior(const GenerateOptions& options,
                                    const std::string& obj_stem = "interior");

// Generates and writes `json_path` (and, for kObj, the OBJ and MTL beside it,
// named after its stem), each file atomically, the JSON last so that it never
// names a file that is not there yet. Creates the folder if needed.
GenerateStats write_generated_interior(const std::filesystem::path& json_path,
                                       const GenerateOptions& options);

}  // namespace penumbra::scene
