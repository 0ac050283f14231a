// The penumbra command line (docs/usage.md): thin; parses, calls
// the library, reports. Bad input exits 2 with the message; nothing is written.
// Each subcommand is in its own file (commands.h); this builds the app,
// parses, sets the worker limit and runs the subcommand given.
#include <CLI/CLI.hpp>
#include <tbb/global_control.h>

#include <cstdio>
#include <exception>
#include <memory>
#include <vector>

#include "app/commands.h"
#include "app/option_flags.h"
#include "util/error.h"

using namespace penumbra;
using namespace penumbra::app;

int main(int argc, char** argv) {
  CLI::App app{"Penumbra: radiosity with discontinuity meshing"};
  app.require_subcommand(1);
  int threads = 0;
  app.add_option("--threads", threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);

  // In this order in --help.
  const std::vector<Command> commands = {
      add_solve_command(app, threads), add_probe_command(app, threads),
      add_reference_command(app, threads), add_render_command(app, threads),
      add_grid_command(app, threads), add_view_command(app),
      add_lines_command(app, threads), add_error_command(app, threads),
      add_generate_command(app),
  };

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    int code = app.exit(e);
    return code == 0 ? 0 : 2;
  }
  std::unique_ptr<tbb::global_control> limit;
  if (threads > 0)
    limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                  std::size_t(threads));

  try {
    for (const auto& c : commands)
      if (*c.subcommand) {
        c.run();
        break;
      }
  } catch (const InputError& e) {
    // The library names options by their fields; the user gave flags.
    std::fprintf(stderr, "penumbra: error: %s\n", e.message(command_line_spelling).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "penumbra: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
