// PNG files through libpng; writes go through writeFileAtomically.
#include "hmr/widgets/image.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"

namespace hmr::widgets {
namespace {

void appendBytes(png_structp png, png_bytep data, png_size_t size) {
  auto* out = static_cast<std::string*>(png_get_io_ptr(png));
  out->append(reinterpret_cast<const char*>(data), size);
}
void flushNothing(png_structp) {}

}  // namespace

void writePng(const std::filesystem::path& path, const Image& image) {
  check(image.width > 0 && image.height > 0 &&
            image.rgb.size() == static_cast<std::size_t>(image.width) * image.height * 3,
        "writePng: image size does not match its pixels");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) throw IoError("cannot start writing " + path.string());
  std::string bytes;
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    throw IoError("cannot encode " + path.string());
  }
  png_set_write_fn(png, &bytes, appendBytes, flushNothing);
  // Fast compression: a 1920x1080 render encodes in ~20 ms instead of ~100 ms at level 6.
  png_set_compression_level(png, 2);
  png_set_IHDR(png, info, static_cast<png_uint_32>(image.width),
               static_cast<png_uint_32>(image.height), 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(image.rgb.data() +
                                             static_cast<std::size_t>(y) * image.width * 3));
  }
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  writeFileAtomically(path, bytes);
}

Image readPng(const std::filesystem::path& path) {
  png_image png{};
  png.version = PNG_IMAGE_VERSION;
  if (!std::filesystem::exists(path)) throw InputError(path.string() + ": no such file");
  if (!png_image_begin_read_from_file(&png, path.string().c_str()))
    throw InputError(path.string() + ": not a PNG file (" + png.message + ")");
  png.format = PNG_FORMAT_RGB;
  Image image;
  image.width = static_cast<int>(png.width);
  image.height = static_cast<int>(png.height);
  image.rgb.resize(PNG_IMAGE_SIZE(png));
  if (!png_image_finish_read(&png, nullptr, image.rgb.data(), 0, nullptr)) {
    const std::string message = png.message;
    png_image_free(&png);
    throw InputError(path.string() + ": bad PNG (" + message + ")");
  }
  return image;
}

ImageDiff compareImages(const Image& actual, const Image& expected, int threshold) {
  ImageDiff d;
  d.same_size = actual.width == expected.width && actual.height == expected.height &&
                actual.rgb.size() == expected.rgb.size();
  if (!d.same_size) return d;
  d.diff = actual;
  const std::size_t n = static_cast<std::size_t>(actual.width) * actual.height;
  std::size_t over = 0;
  double sum = 0;
  for (std::size_t i = 0; i < n; ++i) {
    int worst = 0;
    for (int c = 0; c < 3; ++c) {
      const int delta = std::abs(int(actual.rgb[3 * i + c]) - int(expected.rgb[3 * i + c]));
      worst = std::max(worst, delta);
      sum += delta;
    }
    const bool bad = worst > threshold;
    over += bad ? 1 : 0;
    const auto grey = static_cast<std::uint8_t>(std::min(255, worst * 2));
    d.diff.rgb[3 * i] = bad ? 255 : grey;
    d.diff.rgb[3 * i + 1] = bad ? 0 : grey;
    d.diff.rgb[3 * i + 2] = bad ? 0 : grey;
  }
  d.fraction_over = n ? static_cast<double>(over) / n : 0;
  d.mean_abs = n ? sum / (3.0 * n) : 0;
  return d;
}

}  // namespace hmr::widgets
