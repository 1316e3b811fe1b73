#pragma once
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <string_view>
#include <utility>

namespace hmr {

// A read-only memory map of a file for binary readers (memory stays bounded: pages come and go
// with the page cache). Every access is bounds-checked: reading past the end throws
// InputError naming the file, the offset and what was being read.
class MappedFile {
 public:
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;
  std::size_t size() const { return size_; }
  const std::uint8_t* data() const { return data_; }
  const std::filesystem::path& path() const { return path_; }
  void require(std::uint64_t offset, std::uint64_t bytes, std::string_view what) const;
  template <class T>
  T get(std::uint64_t offset, std::string_view what, bool big_endian = false) const {
    require(offset, sizeof(T), what);
    T v;
    std::memcpy(&v, data_ + offset, sizeof(T));
    if (big_endian) {
      auto* b = reinterpret_cast<unsigned char*>(&v);
      for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
    }
    return v;
  }

 private:
  std::filesystem::path path_;
  const std::uint8_t* data_ = nullptr;
  std::size_t size_ = 0;
};

}  // namespace hmr
