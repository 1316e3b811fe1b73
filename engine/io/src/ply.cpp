#include "hmr/io/ply.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>

#include "hmr/core/error.h"

namespace hmr {
namespace {

// Size in bytes of a PLY type; 0 when unknown.
std::size_t typeSize(const std::string& t) {
  if (t == "char" || t == "uchar" || t == "int8" || t == "uint8") return 1;
  if (t == "short" || t == "ushort" || t == "int16" || t == "uint16") return 2;
  if (t == "int" || t == "uint" || t == "int32" || t == "uint32" || t == "float" || t == "float32")
    return 4;
  if (t == "double" || t == "float64") return 8;
  return 0;
}

template <class T>
T load(const std::uint8_t* p, bool swap) {
  T v;
  std::memcpy(&v, p, sizeof(T));
  if (swap) {
    auto* b = reinterpret_cast<unsigned char*>(&v);
    for (std::size_t i = 0; i < sizeof(T) / 2; ++i) std::swap(b[i], b[sizeof(T) - 1 - i]);
  }
  return v;
}

double loadAs(const std::string& t, const std::uint8_t* p, bool swap) {
  if (t == "char" || t == "int8") return load<std::int8_t>(p, swap);
  if (t == "uchar" || t == "uint8") return load<std::uint8_t>(p, swap);
  if (t == "short" || t == "int16") return load<std::int16_t>(p, swap);
  if (t == "ushort" || t == "uint16") return load<std::uint16_t>(p, swap);
  if (t == "int" || t == "int32") return load<std::int32_t>(p, swap);
  if (t == "uint" || t == "uint32") return load<std::uint32_t>(p, swap);
  if (t == "float" || t == "float32") return load<float>(p, swap);
  return load<double>(p, swap);
}

// Smallest number of bytes one item of `e` takes (lists counted as empty).
std::uint64_t minItemBytes(const PlyElement& e) {
  std::uint64_t n = 0;
  for (const auto& p : e.properties) n += typeSize(p.count_type.empty() ? p.type : p.count_type);
  return n;
}

}  // namespace

int PlyElement::find(const std::string& property) const {
  for (std::size_t i = 0; i < properties.size(); ++i) {
    if (properties[i].name == property) return static_cast<int>(i);
  }
  return -1;
}

const PlyElement* PlyHeader::find(const std::string& element) const {
  for (const auto& e : elements) {
    if (e.name == element) return &e;
  }
  return nullptr;
}

PlyHeader parsePlyHeader(std::span<const std::uint8_t> data, const std::string& file) {
  const std::string_view text(reinterpret_cast<const char*>(data.data()),
                              std::min<std::size_t>(data.size(), 1 << 20));
  if (text.rfind("ply", 0) != 0) throw InputError(file + ": not a PLY file (no 'ply' magic)");
  const std::size_t end = text.find("end_header");
  if (end == std::string_view::npos)
    throw InputError(file + ": PLY header has no 'end_header' (truncated or not a PLY file)");
  PlyHeader h;
  h.data_offset = text.find('\n', end);
  if (h.data_offset == std::string_view::npos)
    throw InputError(file + ": PLY file ends right after 'end_header'");
  ++h.data_offset;
  std::istringstream header{std::string(text.substr(0, end))};
  std::string line;
  int line_no = 0;
  while (std::getline(header, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> h.format;
      if (h.format != "ascii" && h.format != "binary_little_endian" &&
          h.format != "binary_big_endian")
        throw InputError(
            fmt::format("{}: header line {}: unknown PLY format '{}'", file, line_no, h.format));
    } else if (word == "element") {
      PlyElement e;
      long long n = -1;
      ls >> e.name >> n;
      if (!ls || n < 0)
        throw InputError(
            fmt::format("{}: header line {}: bad element line '{}'", file, line_no, line));
      e.count = static_cast<std::uint64_t>(n);
      if (h.find(e.name) != nullptr)
        throw InputError(
            fmt::format("{}: header line {}: element '{}' appears twice", file, line_no, e.name));
      h.elements.push_back(e);
    } else if (word == "property") {
      if (h.elements.empty())
        throw InputError(
            fmt::format("{}: header line {}: property before any element", file, line_no));
      PlyProperty p;
      ls >> p.type;
      if (p.type == "list") ls >> p.count_type >> p.type;
      ls >> p.name;
      if (!ls || typeSize(p.type) == 0 || (!p.count_type.empty() && typeSize(p.count_type) == 0))
        throw InputError(fmt::format("{}: header line {}: bad property '{}'", file, line_no, line));
      h.elements.back().properties.push_back(p);
    } else if (word != "comment" && word != "obj_info" && word != "ply" && !word.empty()) {
      throw InputError(
          fmt::format("{}: header line {}: unknown keyword '{}'", file, line_no, word));
    }
  }
  if (h.format.empty()) throw InputError(file + ": PLY header has no format line");
  // Counts beyond what the file can hold are lies (or truncation); refuse before allocating.
  if (h.format != "ascii") {
    std::uint64_t need = 0;
    for (const auto& e : h.elements) {
      const std::uint64_t b = minItemBytes(e);
      if (b > 0 && e.count > (data.size() - h.data_offset) / b)
        throw InputError(fmt::format(
            "{}: PLY header says {} '{}' items (at least {} bytes each from offset {}), but the "
            "file has only {} bytes",
            file, e.count, e.name, b, h.data_offset, data.size()));
      need += b * e.count;
    }
    if (need > data.size() - h.data_offset)
      throw InputError(
          fmt::format("{}: PLY data needs at least {} bytes from offset {}, the file has {}", file,
                      need, h.data_offset, data.size()));
  } else {
    std::uint64_t items = 0;
    for (const auto& e : h.elements) items += e.count;
    // Each ascii item takes at least two bytes ("0\n").
    if (items > (data.size() - h.data_offset) / 2 + 1)
      throw InputError(
          fmt::format("{}: PLY header says {} items, more than the {} bytes of data can hold", file,
                      items, data.size() - h.data_offset));
  }
  return h;
}

void readPlyData(std::span<const std::uint8_t> data, const std::string& file,
                 const PlyHeader& header,
                 const std::vector<std::pair<std::string, PlyItemFn>>& visitors) {
  const bool ascii = header.format == "ascii";
  const bool swap = header.format == "binary_big_endian";
  std::size_t pos = header.data_offset;
  std::size_t line_no = 0;
  std::vector<double> scalars;
  std::vector<std::int64_t> list;
  const char* text = reinterpret_cast<const char*>(data.data());
  // ascii: next whitespace-separated token as a number.
  auto nextNumber = [&](const PlyElement& e, std::uint64_t item) {
    while (pos < data.size() &&
           (text[pos] == ' ' || text[pos] == '\t' || text[pos] == '\r' || text[pos] == '\n')) {
      if (text[pos] == '\n') ++line_no;
      ++pos;
    }
    std::size_t end = pos;
    while (end < data.size() && !std::isspace(static_cast<unsigned char>(text[end]))) ++end;
    double v = 0;
    const auto r = std::from_chars(text + pos, text + end, v);
    if (pos == end || r.ec != std::errc() || r.ptr != text + end) {
      throw InputError(fmt::format("{}: ascii data line {} ({} item {}): {} '{}'", file,
                                   line_no + 1, e.name, item,
                                   pos == end ? "ends early" : "not a number",
                                   std::string(text + pos, std::min<std::size_t>(end - pos, 20))));
    }
    pos = end;
    return v;
  };
  auto binaryNumber = [&](const std::string& type, const PlyElement& e, std::uint64_t item) {
    const std::size_t n = typeSize(type);
    if (pos + n > data.size())
      throw InputError(fmt::format("{}: truncated at offset {} ({} item {} of {})", file, pos,
                                   e.name, item, e.count));
    const double v = loadAs(type, data.data() + pos, swap);
    pos += n;
    return v;
  };
  for (const PlyElement& e : header.elements) {
    const PlyItemFn* visit = nullptr;
    for (const auto& [name, fn] : visitors) {
      if (name == e.name) visit = &fn;
    }
    // Fixed-size binary elements that nobody wants are skipped in one step.
    bool fixed = true;
    for (const auto& p : e.properties) fixed = fixed && p.count_type.empty();
    if (visit == nullptr && !ascii && fixed) {
      pos += static_cast<std::size_t>(minItemBytes(e) * e.count);
      continue;
    }
    scalars.assign(e.properties.size(), std::numeric_limits<double>::quiet_NaN());
    for (std::uint64_t item = 0; item < e.count; ++item) {
      bool first_list = true;
      list.clear();
      for (std::size_t k = 0; k < e.properties.size(); ++k) {
        const PlyProperty& p = e.properties[k];
        if (p.count_type.empty()) {
          scalars[k] = ascii ? nextNumber(e, item) : binaryNumber(p.type, e, item);
          continue;
        }
        const double n = ascii ? nextNumber(e, item) : binaryNumber(p.count_type, e, item);
        if (!(n >= 0 && n <= 1e6))
          throw InputError(fmt::format("{}: {} item {} has a list of {} entries (offset {})", file,
                                       e.name, item, n, pos));
        for (int j = 0; j < static_cast<int>(n); ++j) {
          const double v = ascii ? nextNumber(e, item) : binaryNumber(p.type, e, item);
          if (!(std::abs(v) < 9e18))
            throw InputError(fmt::format("{}: {} item {}: list entry {} is not an integer", file,
                                         e.name, item, v));
          if (first_list) list.push_back(static_cast<std::int64_t>(v));
        }
        first_list = false;
      }
      if (visit != nullptr) (*visit)(item, scalars.data(), list);
    }
  }
}

}  // namespace hmr
