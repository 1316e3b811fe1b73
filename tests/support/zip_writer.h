#pragma once
// Writes a zip archive from raw entries, for tests that need entries the project's writers
// would never produce (object arrays, odd names).
#include <zip.h>

#include <filesystem>
#include <map>
#include <stdexcept>
#include <string>

namespace hmr::test {

inline void writeZip(const std::filesystem::path& path,
                     const std::map<std::string, std::string>& entries) {
  int code = 0;
  zip_t* z = zip_open(path.c_str(), ZIP_CREATE | ZIP_TRUNCATE, &code);
  if (z == nullptr) throw std::runtime_error("zip_open failed");
  for (const auto& [name, bytes] : entries) {
    zip_source_t* s = zip_source_buffer(z, bytes.data(), bytes.size(), 0);
    if (s == nullptr || zip_file_add(z, name.c_str(), s, ZIP_FL_OVERWRITE) < 0)
      throw std::runtime_error("zip add failed");
  }
  if (zip_close(z) != 0) throw std::runtime_error("zip_close failed");
}

}  // namespace hmr::test
