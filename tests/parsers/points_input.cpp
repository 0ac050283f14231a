// The points file of `penumbra probe` and `penumbra reference`
// (output::read_probe_points) on one input: a CSV file.
#include "output/probe.h"
#include "parsers/parser_input.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace penumbra;
  static const parsers::InputFolder folder;
  const std::filesystem::path path = folder.write(data, size, {"points.csv"});
  // probe.h: each point on its line of the file, finite, with a unit normal.
  auto check = [](const std::vector<output::ProbePoint>& points) {
    int previous_line = 0;
    for (const output::ProbePoint& p : points) {
      PENUMBRA_CHECK_LT(previous_line, p.line);
      previous_line = p.line;
      for (int c = 0; c < 3; ++c) PENUMBRA_CHECK(std::isfinite(p.position[c]));
      PENUMBRA_CHECK_LE(std::abs(length(p.normal) - 1), 1e-12);
    }
  };
  return parsers::expect_value_or_input_error([&] { return output::read_probe_points(path); },
                                              check);
}
