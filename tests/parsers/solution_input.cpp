// solution.json as `penumbra probe`, `render` and `error` read it back
// (output::read_solution) on one input: a JSON file.
#include "basis/dofs.h"
#include "mesh/mesh.h"
#include "output/solution_io.h"
#include "parsers/parser_input.h"
#include "pipeline/solution.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace penumbra;
  static const parsers::InputFolder folder;
  const std::filesystem::path path = folder.write(data, size, {"solution.json"});
  // solution_io.h: a mesh that keeps the meshers' rules, and one value of
  // each kind per unknown of its mesh and basis.
  auto check = [](const pipeline::Solution& s) {
    PENUMBRA_CHECK_EQ(mesh::mesh_defect(s.mesh, s.mesh.face_elements.size()), std::string());
    const std::size_t unknowns = std::size_t(pipeline::unknown_count(s));
    PENUMBRA_CHECK_EQ(s.reflected.size(), unknowns);
    PENUMBRA_CHECK_EQ(s.radiosity.size(), unknowns);
    PENUMBRA_CHECK_EQ(s.irradiance.size(), unknowns);
    for (const Rgb& b : s.radiosity)
      for (int c = 0; c < 3; ++c) PENUMBRA_CHECK(std::isfinite(b[c]));
  };
  return parsers::expect_value_or_input_error([&] { return output::read_solution(path); },
                                              check);
}
