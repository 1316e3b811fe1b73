// LAS 1.2-1.4 point clouds.
#include "fuzz_frame_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hmr::fuzz::readFrameWith("las", hmr::fuzz::writeScratch("fuzz.las", data, size));
  return 0;
}
