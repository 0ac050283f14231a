// Bad user input: an exception whose message is "where: rule broken". Library
// code throws it; only the command line catches it (prints, exits 2).
#pragma once

#include <stdexcept>
#include <string>

namespace penumbra {

class InputError : public std::runtime_error {
 public:
  // `where` is "file", "file:line" or "file: face 12"; `rule` says what is wrong.
  InputError(const std::string& where, const std::string& rule)
      : std::runtime_error(where.empty() ? rule : where + ": " + rule) {}
};

}  // namespace penumbra
