// KITTI scans with their label and calibration files. The input is split: two little-endian
// u16 lengths, then the label text, the calibration text, and the scan's bytes.
#include <algorithm>

#include "fuzz_frame_reader.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 4) return 0;
  const std::size_t n_label = std::min<std::size_t>(data[0] | data[1] << 8, size - 4);
  const std::size_t n_calib = std::min<std::size_t>(data[2] | data[3] << 8, size - 4 - n_label);
  const std::uint8_t* p = data + 4;
  hmr::fuzz::writeScratch("kitti/label_2/0.txt", p, n_label);
  hmr::fuzz::writeScratch("kitti/calib/0.txt", p + n_label, n_calib);
  const std::size_t rest = size - 4 - n_label - n_calib;
  hmr::fuzz::readFrameWith(
      "kitti", hmr::fuzz::writeScratch("kitti/velodyne/0.bin", p + n_label + n_calib, rest));
  return 0;
}
