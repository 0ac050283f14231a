#include "app/option_flags.h"

namespace penumbra::app {

// Every option's field is spelt as its flag is, '_' for '-': the fields were
// named after the flags (SolveArguments' memory_limit, GB, is --memory-limit).
// A field named otherwise would need its flag looked up here;
// tests/app/option_flags_cli_test.cpp fails if a field the library names has
// no flag the command line takes.
std::string option_flag(const std::string& field) {
  std::string flag = "--" + field;
  for (char& c : flag)
    if (c == '_') c = '-';
  return flag;
}

std::string command_line_spelling(const OptionName& option) {
  const std::string flag = option_flag(option.field);
  return option.value.empty() ? flag : flag + " " + option.value;
}

}  // namespace penumbra::app
