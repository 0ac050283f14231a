// Bad user input: an exception whose message is "where: rule broken". Library
// code throws it; only the front ends catch it (the command line prints it
// and exits 2, the Python module raises penumbra.InputError).
//
// Options: the library names an option by its field, as the options structs
// and the Python keywords spell it (max_edge, memory_limit, plane), never by
// a command-line flag. An OptionError is about one option; any rule may name
// other options (option("transport", "dense")). Each front end spells them
// its own way: what() as "max_edge" and "transport = dense", the command line
// as "--max-edge" and "--transport dense" (app/option_flags.h). A field is
// written as a string literal in OptionError("...") or option("...") only:
// tests/app/option_flags_cli_test.cpp reads the fields there from the
// source and checks that each is a flag of the command line.
// docs/conventions.md, "Options and errors".
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace penumbra {

// An option named in a message: its field and, when the message is about
// one value of it, that value as text ({"transport", "dense"}, {"face", "7"},
// {"max_edge", ""}). An empty value names the option alone, or a switch
// turned on ({"direct_only", ""}).
struct OptionName {
  std::string field;
  std::string value;
};

inline OptionName option(std::string field, std::string value = {}) {
  return {std::move(field), std::move(value)};
}

// How a front end writes an option.
using OptionSpelling = std::string (*)(const OptionName&);

// The library's own spelling, what() uses: "max_edge", "transport = dense".
std::string field_spelling(const OptionName& option);

// The text of a rule, in which options may be named:
//   "progressive refinement needs " + option("transport", "dense")
// A plain string converts to it, so most rules are written as strings.
class RuleText {
 public:
  RuleText(std::string text) { append(std::move(text)); }
  RuleText(const char* text) { append(text); }
  RuleText(OptionName option) { append(std::move(option)); }

  RuleText& append(std::string text);
  RuleText& append(OptionName option);
  std::string spelled(OptionSpelling spell) const;

 private:
  struct Part {
    std::string text;  // the text, or the option's field
    std::string value;
    bool is_option = false;
  };
  std::vector<Part> parts;
};

inline RuleText operator+(RuleText rule, std::string text) {
  return std::move(rule.append(std::move(text)));
}
inline RuleText operator+(RuleText rule, const char* text) { return std::move(rule.append(text)); }
inline RuleText operator+(RuleText rule, OptionName option) {
  return std::move(rule.append(std::move(option)));
}
inline RuleText operator+(std::string text, OptionName option) {
  return RuleText(std::move(text)) + std::move(option);
}
inline RuleText operator+(const char* text, OptionName option) {
  return RuleText(text) + std::move(option);
}

class InputError : public std::runtime_error {
 public:
  // `where` is "file", "file:line" or "file: face 12"; `rule` says what is wrong.
  InputError(const std::string& where, RuleText rule) : InputError({}, where, std::move(rule)) {}

  // The message with options spelled by `spell` (what() is
  // message(field_spelling)).
  std::string message(OptionSpelling spell) const;

 protected:
  // An option's error: `where` is empty and the option takes its place.
  InputError(OptionName option, const std::string& where, RuleText rule);

  OptionName subject;  // field empty for an error that is not an option's

 private:
  static std::string compose(const OptionName& subject, const std::string& where,
                             const RuleText& rule, OptionSpelling spell);

  std::string where;
  RuleText rule;
};

// Bad input in one option: "max_edge: value -1 is not a positive number",
// "plane = q=1: expected AXIS=VALUE ...".
class OptionError : public InputError {
 public:
  OptionError(OptionName option, RuleText rule)
      : InputError(std::move(option), {}, std::move(rule)) {}
  OptionError(std::string field, RuleText rule)
      : OptionError(OptionName{std::move(field), {}}, std::move(rule)) {}
  OptionError(const char* field, RuleText rule)
      : OptionError(std::string(field), std::move(rule)) {}

  // The option's field ("max_edge").
  const std::string& option() const { return subject.field; }
};

}  // namespace penumbra
