// A bound on how deeply a JSON text nests, checked on the text before it is
// parsed: nlohmann's parser is iterative, but copying and destroying the
// parsed value recurse once per level, so a document nested 200,000 deep
// overflows the stack. Penumbra's files nest at most a few levels (a scene:
// polygons, a polygon, its vertices, a vertex), so a limit far above that
// costs nothing.
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

#include "util/error.h"

namespace penumbra {

constexpr int kMaxJsonDepth = 64;

// Throws InputError("path:line", ...) at the first bracket or brace that
// opens level kMaxJsonDepth + 1 (outside strings; escapes are skipped).
inline void check_json_depth(std::string_view text, const std::string& path) {
  int depth = 0, line = 1;
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') {
      in_string = true;
    } else if (c == '[' || c == '{') {
      if (++depth > kMaxJsonDepth)
        throw InputError(path + ":" + std::to_string(line),
                         "JSON nested deeper than " + std::to_string(kMaxJsonDepth) +
                             " levels (a Penumbra file needs a few)");
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
}

}  // namespace penumbra
