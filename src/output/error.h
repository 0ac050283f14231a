// The L2 error measure of Heckbert 1992 (section 1.3, figure 2): "the square
// root of the integral of the squared difference between the approximation
// and a reference solution", per RGB channel, over every face of the scene.
//
// The integral is computed by quadrature inside the elements of one mesh:
// every element is split into 4^level congruent sub-triangles (each edge
// halved `level` times) and D. A. Dunavant's symmetric 7-point rule of degree
// 5 ("High degree efficient symmetric Gaussian quadrature rules for the
// triangle", International Journal for Numerical Methods in Engineering 21,
// 1985, table of degree 5) is applied on each. The rule is exact for
// polynomials of degree 5, so a squared difference of two functions that are
// polynomials of degree 2 inside every element integrates exactly at any
// level; the subdivision is for what is not polynomial there: the exact
// direct light (smooth between critical curves, but not a polynomial), and a
// solution evaluated on the elements of another mesh (its jumps and kinks
// then cut through the quadrature elements).
//
// What is compared is the reflected radiosity B - E, not B: an emitter's own
// exitance E is known exactly by every solution, and it is usually far larger
// than the light reflected anywhere, so it would swamp both the difference
// and the reference norm (a 1 m^2 lamp of 10 W/m^2 over a floor that reflects
// 1 W/m^2 would make every relative error look ten times smaller than it is).
// For the exact reference, B - E is rho H_direct with H_direct by
// back-projection (transport/exact_direct.h), which is the first bounce only:
// it is a reference for direct-only solutions.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "geometry/vec.h"
#include "mesh/mesh.h"
#include "output/field.h"
#include "scene/scene.h"
#include "pipeline/solution.h"

namespace penumbra::output {

// A symmetric quadrature rule on a triangle: barycentric points and weights
// that sum to 1 (the integral is the area times the weighted sum).
struct TriangleRule {
  std::string name;
  int degree = 0;  // exact for polynomials up to this total degree
  std::vector<std::array<double, 3>> points;
  std::vector<double> weights;
};

// Dunavant's 7-point rule of degree 5.
const TriangleRule& dunavant7();

// The subdivision level `penumbra error` uses unless told otherwise, chosen
// by measurement on the paper's square-light scene (docs/usage.md, "error").
constexpr int kDefaultErrorLevel = 2;
constexpr int kMaxErrorLevel = 10;  // 4^10 sub-triangles per element

// A function on the scene's surfaces: its value at a world point of a face.
// Called concurrently from several threads.
using SurfaceFunction = std::function<Rgb(int face, const Vec3& point)>;

struct L2Options {
  int level = kDefaultErrorLevel;  // each element is split into 4^level sub-triangles
  bool show_progress = true;       // a progress line on a terminal (util/progress.h)
};

struct L2Difference {
  Rgb absolute;        // sqrt of the integral of (b - reference)^2, per channel
  Rgb reference_norm;  // sqrt of the integral of reference^2, per channel
  // absolute / reference_norm per channel; 0 where both are 0, infinite where
  // only the reference norm is.
  Rgb relative;
  // One number for the whole RGB function: the relative L2 error of the
  // vector-valued function, sqrt(sum_c abs_c^2) / sqrt(sum_c ref_c^2). Unlike
  // the channel sum it cannot hide an error of one channel behind an opposite
  // one of another; unlike the largest channel it does not let a channel
  // that carries almost no light (a blue channel under a red lamp) dominate.
  double summary_relative = 0;
  double summary_absolute = 0;  // sqrt(sum_c abs_c^2)
  double area = 0;              // m^2 integrated over (the quadrature mesh's area)
  std::size_t elements = 0;     // of the quadrature mesh
  std::uint64_t points = 0;     // quadrature points: elements * 7 * 4^level
  int level = 0;
};

// sqrt of the integral over every element of `quadrature_mesh` of the
// squared difference b - reference, per channel. Parallel over elements and
// deterministic: each element's integral is summed in a fixed order, then the
// elements in index order, whatever the thread count. Throws InputError for a
// level outside [0, kMaxErrorLevel].
L2Difference l2_difference(const mesh::Mesh& quadrature_mesh, const SurfaceFunction& b,
                           const SurfaceFunction& reference, const L2Options& options = {});

// B - E of a solution through its basis (RadiosityField), E the exitance of
// the face's material. The field (and the scene) must outlive the function.
SurfaceFunction reflected_radiosity(const scene::Scene& scene, const RadiosityField& field);

// The error of a direct-only solution against the exact direct light
// (rho H_direct by back-projection), by quadrature on the solution's own
// mesh. Throws InputError naming `where` (the solution file) if the solution
// was not solved direct-only: the exact reference has no interreflection.
L2Difference error_against_exact(const scene::Scene& scene, const pipeline::Solution& solution,
                                 const L2Options& options = {},
                                 const std::string& where = "solution");

// The error of `solution` against another solution `reference` of the same
// scene, by quadrature on the elements of the finer of the two meshes (more
// elements; the solution's own on a tie). Throws InputError naming the two
// files (`where`, `reference_where`) if the solutions are of different scene
// files or their face counts differ. `used_reference_mesh`, if given, is set
// to whether the reference's mesh was the quadrature mesh.
L2Difference error_between(const scene::Scene& scene, const pipeline::Solution& solution,
                           const pipeline::Solution& reference, const L2Options& options = {},
                           const std::string& where = "solution",
                           const std::string& reference_where = "reference",
                           bool* used_reference_mesh = nullptr);

// What `penumbra error` writes (OUT/error.json): the comparison and where it
// came from.
struct ErrorReport {
  std::string solution;   // the solved folder
  std::string scene;      // its scene file
  std::string reference;  // "exact" or the reference's solved folder
  std::string quadrature_mesh = "solution";  // "solution" or "reference"
  std::size_t elements = 0;                  // of the solution
  std::optional<std::size_t> dofs;           // from the solution's stats.json
  std::size_t reference_elements = 0;        // of a reference solution (0: exact)
  std::optional<std::size_t> reference_dofs;
  L2Difference l2;
  double seconds = 0;
};

// The `dofs` of a solved folder's stats.json, if the file is there and has it.
std::optional<std::size_t> read_stats_dofs(const std::filesystem::path& out_dir);

// Writes the report as JSON (atomically: a temporary file, then a rename).
void write_error_json(const std::filesystem::path& path, const ErrorReport& report);

}  // namespace penumbra::output
