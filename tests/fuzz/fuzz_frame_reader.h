#pragma once
// A harness body for one frame reader, found by name in the registry.
#include "fuzz_support.h"
#include "hmr/plugins/builtin_readers.h"

namespace hmr::fuzz {

inline void readFrameWith(const std::string& reader, const std::filesystem::path& path) {
  const FrameReader* r = builtinReaders().find(reader);
  if (r == nullptr) __builtin_trap();  // no reader of that name
  ReadOptions options;
  options.max_points = 1'000'000;  // keep the fuzzer's memory small; the limit itself is tested
  acceptBadInput([&] {
    (void)r->score(path, readFileHead(path));
    (void)r->read(path, options);
  });
}

}  // namespace hmr::fuzz
