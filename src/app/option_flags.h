// The command line's side of "Options and errors" (docs/conventions.md): the
// library names an option by its field (util/error.h); the command line
// prints the flag that sets it.
#pragma once

#include <string>

#include "util/error.h"

namespace penumbra::app {

// The flag of the option the library calls `field`: "--" and the field with
// '_' spelt '-' (max_edge: --max-edge).
std::string option_flag(const std::string& field);

// An option as the command line writes it: "--max-edge", "--transport dense"
// (an OptionSpelling, for InputError::message).
std::string command_line_spelling(const OptionName& option);

}  // namespace penumbra::app
