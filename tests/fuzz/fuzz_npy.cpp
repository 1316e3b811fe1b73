// .npy arrays held in memory (the npz entries' format).
#include <string_view>

#include "fuzz_support.h"
#include "hmr/io/npy.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hmr::fuzz::acceptBadInput([&] {
    const hmr::NpyArray a =
        hmr::parseNpy(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.npy");
    (void)a.values<double>();
  });
  return 0;
}
