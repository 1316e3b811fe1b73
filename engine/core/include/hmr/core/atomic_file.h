#pragma once
// Atomic file replacement, the one way the project writes files a user keeps.
// The content goes to a temporary file in the same folder, is flushed to disk (fsync), and is
// renamed over the destination; the folder is then fsynced. A reader therefore sees either the
// old complete file or the new complete file, even if the writer is killed mid-way.
// Throws hmr::IoError when the file system refuses; the temporary file is removed.
#include <filesystem>
#include <functional>
#include <string_view>

namespace hmr {

// Creates `dir` and its parents (nothing when it exists); IoError naming it when refused.
void createDirectories(const std::filesystem::path& dir);

// Writes `bytes` to `path` atomically.
void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes);

// Calls `write_temp(temp_path)`, which must create the file at temp_path (by any means, e.g. a
// library that opens the path itself), then commits it over `path` atomically. Exceptions from
// `write_temp` propagate after the temporary file is removed.
void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& write_temp);

}  // namespace hmr
