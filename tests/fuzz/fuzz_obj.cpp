// Wavefront OBJ meshes.
#include "fuzz_support.h"
#include "hmr/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hmr::fuzz::writeScratch("fuzz.obj", data, size);
  hmr::fuzz::acceptBadInput([&] { (void)hmr::readMesh(path); });
  return 0;
}
