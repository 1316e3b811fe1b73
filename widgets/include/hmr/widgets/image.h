#pragma once
// RGB images and PNG files (libpng), for headless renders and their regression tests.
#include <cstdint>
#include <filesystem>
#include <vector>

namespace hmr::widgets {

struct Image {
  int width = 0, height = 0;
  std::vector<std::uint8_t> rgb;  // width * height * 3, top row first
  bool empty() const { return rgb.empty(); }
};

// Throws hmr::IoError when the file cannot be written (written atomically).
void writePng(const std::filesystem::path& path, const Image& image);
// Throws hmr::InputError naming the file when it is missing or not a PNG.
Image readPng(const std::filesystem::path& path);

// How two images of the same size differ: the share of pixels whose largest channel difference
// exceeds `threshold` (0-255), the mean absolute difference, and a difference image (black where
// equal, red where a pixel exceeds the threshold, grey for smaller differences).
struct ImageDiff {
  bool same_size = false;
  double fraction_over = 1;
  double mean_abs = 255;
  Image diff;
};
ImageDiff compareImages(const Image& actual, const Image& expected, int threshold);

}  // namespace hmr::widgets
