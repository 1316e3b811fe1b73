// PCD frames (header check, then PCL).
#include "fuzz_frame_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hmr::fuzz::readFrameWith("pcd", hmr::fuzz::writeScratch("fuzz.pcd", data, size));
  return 0;
}
