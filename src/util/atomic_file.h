// Outputs are written atomically: into a temporary file beside the target,
// then renamed over it, so a reader never sees a partial file.
#pragma once

#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace penumbra {

// Calls `write` with a stream on a temporary file, then renames it to `path`.
// Throws std::runtime_error (naming the path) if writing or renaming fails.
void write_file_atomically(const std::filesystem::path& path,
                           const std::function<void(std::ostream&)>& write);

// Same for a byte buffer.
void write_bytes_atomically(const std::filesystem::path& path, const std::string& bytes);

}  // namespace penumbra
