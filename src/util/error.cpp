#include "util/error.h"

namespace penumbra {

std::string field_spelling(const OptionName& option) {
  return option.value.empty() ? option.field : option.field + " = " + option.value;
}

RuleText& RuleText::append(std::string text) {
  parts.push_back({std::move(text), {}, false});
  return *this;
}

RuleText& RuleText::append(OptionName option) {
  parts.push_back({std::move(option.field), std::move(option.value), true});
  return *this;
}

std::string RuleText::spelled(OptionSpelling spell) const {
  std::string s;
  for (const Part& p : parts) s += p.is_option ? spell({p.text, p.value}) : p.text;
  return s;
}

InputError::InputError(OptionName option, const std::string& at, RuleText text)
    : std::runtime_error(compose(option, at, text, field_spelling)),
      subject(std::move(option)),
      where(at),
      rule(std::move(text)) {}

std::string InputError::compose(const OptionName& subject, const std::string& where,
                                const RuleText& rule, OptionSpelling spell) {
  const std::string w = subject.field.empty() ? where : spell(subject);
  const std::string r = rule.spelled(spell);
  return w.empty() ? r : w + ": " + r;
}

std::string InputError::message(OptionSpelling spell) const {
  return compose(subject, where, rule, spell);
}

}  // namespace penumbra
