// nuScenes sweeps with their boxes export. The input is split: a little-endian u16 length, then
// the boxes JSON, then the sweep's bytes.
#include <algorithm>

#include "fuzz_frame_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 2) return 0;
  const std::size_t n_boxes = std::min<std::size_t>(data[0] | data[1] << 8, size - 2);
  hmr::fuzz::writeScratch("nuscenes/0.boxes.json", data + 2, n_boxes);
  hmr::fuzz::readFrameWith(
      "nuscenes",
      hmr::fuzz::writeScratch("nuscenes/0.pcd.bin", data + 2 + n_boxes, size - 2 - n_boxes));
  return 0;
}
