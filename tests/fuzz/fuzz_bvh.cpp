// BVH motion files.
#include "fuzz_support.h"
#include "hmr/sim/bvh.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hmr::fuzz::acceptBadInput([&] {
    (void)hmr::parseBvh(std::string(reinterpret_cast<const char*>(data), size), "fuzz.bvh");
  });
  return 0;
}
