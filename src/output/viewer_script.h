// The browser viewer's script: viewer/src/viewer.js with three.js, bundled
// and minified by esbuild at build time and compiled into the binary
// (viewer/CMakeLists.txt, viewer/embed.mjs). It holds no "</script".
#pragma once

#include <cstddef>

namespace penumbra::output {

extern const char kViewerScript[];
extern const std::size_t kViewerScriptSize;

}  // namespace penumbra::output
