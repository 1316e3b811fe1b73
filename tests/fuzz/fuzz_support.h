#pragma once
// Shared pieces of the libFuzzer harnesses (one per parser, fuzz_<name>.cpp). A harness feeds
// the bytes to a parser and accepts only the project's "bad input" errors (hmr::InputError,
// hmr::IoError); anything else (a crash, a sanitizer report, another exception, a hang) is a
// finding. The same sources build `replay_<name>`, which runs files through the harness: the
// regression tests over tests/fuzz/regressions/<name>/ and the bad-input corpus.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include "hmr/core/error.h"

namespace hmr::fuzz {

// A scratch folder per process (in /dev/shm when there is one: no disk traffic).
inline const std::filesystem::path& scratchDir() {
  static const std::filesystem::path dir = [] {
    std::error_code ec;
    const std::filesystem::path base = std::filesystem::is_directory("/dev/shm", ec)
                                           ? "/dev/shm"
                                           : std::filesystem::temp_directory_path();
    auto d = base / ("hmr_fuzz_" + std::to_string(::getpid()));
    std::filesystem::create_directories(d);
    return d;
  }();
  return dir;
}

inline std::filesystem::path writeScratch(const std::string& name, const std::uint8_t* data,
                                          std::size_t size) {
  const auto path = scratchDir() / name;
  std::filesystem::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

template <class F>
void acceptBadInput(F&& parse) {
  try {
    parse();
  } catch (const InputError&) {
  } catch (const IoError&) {
  }
}

}  // namespace hmr::fuzz
