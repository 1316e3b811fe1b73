#pragma once
// PLY files (ascii, binary_little_endian, binary_big_endian), any elements in any order, scalar
// and list properties of every PLY type. Used by the mesh reader and the point-cloud reader.
// Errors throw hmr::InputError naming the file, the element, the item and the byte offset (or
// line, for ascii); counts in the header are checked against the file size before anything is
// allocated.
#include <cstdint>
#include <functional>
#include <span>
#include <string>
#include <vector>

namespace hmr {

struct PlyProperty {
  std::string name;
  std::string type;        // char uchar short ushort int uint float double (or int8 ... float64)
  std::string count_type;  // non-empty for list properties
};

struct PlyElement {
  std::string name;
  std::uint64_t count = 0;
  std::vector<PlyProperty> properties;
  int find(const std::string& property) const;  // index or -1
};

struct PlyHeader {
  std::string format;  // ascii, binary_little_endian, binary_big_endian
  std::vector<PlyElement> elements;
  std::size_t data_offset = 0;
  const PlyElement* find(const std::string& element) const;
};

PlyHeader parsePlyHeader(std::span<const std::uint8_t> data, const std::string& file);

// Called once per item of a visited element: `scalars` holds the element's scalar properties in
// header order (list properties hold NaN there), `list` the first list property's entries.
using PlyItemFn = std::function<void(std::uint64_t item, const double* scalars,
                                     const std::vector<std::int64_t>& list)>;

// Walks all elements in order, calling `visit` for those named in `visitors` (others are
// skipped).
void readPlyData(std::span<const std::uint8_t> data, const std::string& file,
                 const PlyHeader& header,
                 const std::vector<std::pair<std::string, PlyItemFn>>& visitors);

}  // namespace hmr
