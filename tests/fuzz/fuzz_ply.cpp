// PLY point clouds and meshes (one parser, hmr/io/ply.h).
#include "fuzz_frame_reader.h"
#include "hmr/io/mesh_io.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hmr::fuzz::writeScratch("fuzz.ply", data, size);
  hmr::fuzz::readFrameWith("ply", path);
  hmr::fuzz::acceptBadInput([&] { (void)hmr::readMesh(path); });
  return 0;
}
