// The subcommands of the penumbra command line (docs/usage.md). Each one
// registers itself on the CLI11 app with its options (the only place that
// spells `--flags`) and returns what to run once the command line is parsed;
// main() builds the app, parses and runs the one given.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>

namespace penumbra::app {

struct Command {
  CLI::App* subcommand = nullptr;  // true once parsed if it was given
  std::function<void()> run;       // throws InputError on bad input
};

// Each adds its subcommand to `app`; `threads` is the --threads the app and
// its subcommands share (the worker limit itself is set by main).
Command add_solve_command(CLI::App& app, int& threads);      // solve_command.cpp
Command add_probe_command(CLI::App& app, int& threads);      // probe_command.cpp
Command add_reference_command(CLI::App& app, int& threads);  // probe_command.cpp
Command add_render_command(CLI::App& app, int& threads);     // render_command.cpp
Command add_grid_command(CLI::App& app, int& threads);       // grid_command.cpp
Command add_view_command(CLI::App& app);                     // view_command.cpp
Command add_lines_command(CLI::App& app, int& threads);      // lines_command.cpp
Command add_error_command(CLI::App& app, int& threads);      // error_command.cpp
Command add_generate_command(CLI::App& app);                 // generate_command.cpp

}  // namespace penumbra::app
