#include "hmr/core/atomic_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <string>

#include "hmr/core/error.h"

namespace hmr {
namespace {

std::string errnoText() {
  return std::strerror(errno);
}

void fsyncPath(const std::filesystem::path& path, bool directory) {
  const int fd = ::open(path.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw IoError("cannot open '" + path.string() + "' to sync it: " + errnoText());
  const int rc = ::fsync(fd);
  const std::string reason = rc != 0 ? errnoText() : std::string();
  ::close(fd);
  if (rc != 0) throw IoError("cannot sync '" + path.string() + "': " + reason);
}

std::filesystem::path tempPathFor(const std::filesystem::path& path) {
  static std::atomic<unsigned> counter{0};
  std::filesystem::path temp = path;
  temp += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
  return temp;
}

}  // namespace

void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& write_temp) {
  const std::filesystem::path parent =
      path.has_parent_path() ? path.parent_path() : std::filesystem::path(".");
  std::error_code ec;
  std::filesystem::create_directories(parent, ec);
  if (ec) throw IoError("cannot create folder '" + parent.string() + "': " + ec.message());
  const std::filesystem::path temp = tempPathFor(path);
  try {
    write_temp(temp);
    fsyncPath(temp, false);
    if (std::rename(temp.c_str(), path.c_str()) != 0) {
      throw IoError("cannot rename '" + temp.string() + "' to '" + path.string() +
                    "': " + errnoText());
    }
  } catch (...) {
    std::filesystem::remove(temp, ec);
    throw;
  }
  fsyncPath(parent, true);
}

void writeFileAtomically(const std::filesystem::path& path, std::string_view bytes) {
  writeFileAtomically(path, [&](const std::filesystem::path& temp) {
    std::ofstream out(temp, std::ios::binary | std::ios::trunc);
    if (!out) throw IoError("cannot create '" + temp.string() + "': " + errnoText());
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) throw IoError("cannot write '" + temp.string() + "': " + errnoText());
  });
}

void createDirectories(const std::filesystem::path& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw IoError(dir.string() + ": cannot create the folder: " + ec.message());
}

}  // namespace hmr
