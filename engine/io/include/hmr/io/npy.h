#pragma once
// NumPy .npy arrays and .npz archives (a zip of .npy entries, stored or deflated).
// Supported element types: f4, f8, i1, i2, i4, i8, u1, u2, u4, u8, b1, either byte order
// (big-endian data is swapped on read), C or Fortran order (Fortran data is reordered to C order
// on read). Other types (unicode strings '<U3', object arrays '|O' holding pickled Python objects)
// are refused with a message naming the key and the type; objects are never unpickled. Readers
// that need only some keys (a body model from an SMPL+H / SMPL-X file that also carries strings
// and pickled objects) pass a key filter: other entries are skipped unparsed. All readers throw
// hmr::InputError naming the file (and the key) on malformed input; writers throw hmr::IoError.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <string_view>
#include <vector>

namespace hmr {

enum class DType {
  kFloat32,
  kFloat64,
  kInt32,
  kInt64,
  kUInt32,
  kUInt64,
  kUInt8,
  kBool,
  kInt8,
  kInt16,
  kUInt16
};

std::size_t dtypeSize(DType dtype);
const char* dtypeDescr(DType dtype);  // e.g. "<f8"

// An n-dimensional array in C (row-major) order, elements stored as little-endian bytes.
struct NpyArray {
  DType dtype = DType::kFloat64;
  std::vector<std::size_t> shape;
  std::vector<std::byte> bytes;
  // > 0: numpy unicode strings of this many characters ('<U{n}', UTF-32LE); `dtype` is then
  // unused. Written only (fromString); readers refuse such entries or skip them by key.
  std::size_t unicode_chars = 0;

  std::size_t size() const;                              // number of elements
  static NpyArray fromString(const std::string& ascii);  // a 0-d '<U{n}' array
  // All elements converted to T (C order).
  template <typename T>
  std::vector<T> values() const;

  template <typename T>
  static NpyArray fromValues(std::vector<std::size_t> shape, const std::vector<T>& values);
};

// Parses one .npy file held in memory. `what` names it in error messages ("a.npz, key 'f'").
NpyArray parseNpy(std::string_view data, const std::string& what);
std::string serializeNpy(const NpyArray& array);

using NpzArchive = std::map<std::string, NpyArray>;

// Reads every `*.npy` entry of an .npz; keys are the entry names without ".npy".
// Entries larger than `max_entry_bytes` are refused (memory stays bounded).
NpzArchive readNpz(const std::filesystem::path& path,
                   std::uint64_t max_entry_bytes = std::uint64_t{1} << 30);

// Reads only the entries whose key `wanted` accepts; the others are neither decompressed nor
// parsed (whatever they hold: strings, pickled objects, unsupported types).
using NpzKeyFilter = std::function<bool(const std::string& key)>;
NpzArchive readNpz(const std::filesystem::path& path, const NpzKeyFilter& wanted,
                   std::uint64_t max_entry_bytes = std::uint64_t{1} << 30);

// The array under `key`. A missing key throws InputError "<file>: missing key '<key>'", followed
// by " (<contents>)" when given, e.g. "a pose prior has weights, means, precision_cholesky".
const NpyArray& requireKey(const NpzArchive& archive, const std::string& key,
                           const std::string& file, std::string_view contents = {});

// Writes an .npz atomically; `compress` deflates the entries (as numpy.savez_compressed).
void writeNpz(const std::filesystem::path& path, const NpzArchive& archive, bool compress = false);

}  // namespace hmr
