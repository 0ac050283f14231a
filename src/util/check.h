// Always-on invariant checks for programming errors (not for bad input, which
// throws penumbra::InputError). A failed check prints both operands and aborts.
#pragma once

#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace penumbra::detail {
[[noreturn]] inline void check_failed(const char* file, int line, const char* expr,
                                      const std::string& values) {
  std::fprintf(stderr, "%s:%d: internal check failed: %s %s\n", file, line, expr, values.c_str());
  std::abort();
}
template <typename A, typename B>
std::string format_operands(const A& a, const B& b) {
  std::ostringstream s;
  s << "(" << a << " vs " << b << ")";
  return s.str();
}
}  // namespace penumbra::detail

#define PENUMBRA_CHECK(cond)                                                  \
  do {                                                                        \
    if (!(cond)) ::penumbra::detail::check_failed(__FILE__, __LINE__, #cond, ""); \
  } while (0)

#define PENUMBRA_CHECK_OP(a, op, b)                                                  \
  do {                                                                               \
    if (!((a)op(b)))                                                                 \
      ::penumbra::detail::check_failed(__FILE__, __LINE__, #a " " #op " " #b,        \
                                       ::penumbra::detail::format_operands((a), (b))); \
  } while (0)

#define PENUMBRA_CHECK_LT(a, b) PENUMBRA_CHECK_OP(a, <, b)
#define PENUMBRA_CHECK_LE(a, b) PENUMBRA_CHECK_OP(a, <=, b)
#define PENUMBRA_CHECK_EQ(a, b) PENUMBRA_CHECK_OP(a, ==, b)
#define PENUMBRA_CHECK_GE(a, b) PENUMBRA_CHECK_OP(a, >=, b)

#ifdef NDEBUG
#define PENUMBRA_DCHECK(cond) \
  do {                        \
  } while (0)
#else
#define PENUMBRA_DCHECK(cond) PENUMBRA_CHECK(cond)
#endif
