#include "hmr/io/npy.h"

#include <fmt/format.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cstring>
#include <limits>
#include <type_traits>

#include "hmr/core/error.h"

static_assert(std::endian::native == std::endian::little, "the npy code assumes little endian");

namespace hmr {
namespace {

constexpr std::string_view kMagic = "\x93NUMPY";

struct Header {
  std::string descr;
  bool fortran_order = false;
  std::vector<std::size_t> shape;
};

// A minimal parser for the Python dict literal of an .npy header, e.g.
// {'descr': '<f8', 'fortran_order': False, 'shape': (6890, 3), }
class HeaderParser {
 public:
  HeaderParser(std::string_view text, const std::string& what) : text_(text), what_(what) {}

  Header parse() {
    Header header;
    bool has_descr = false, has_order = false, has_shape = false;
    expect('{');
    while (true) {
      skipSpace();
      if (peek() == '}') break;
      const std::string key = parseString();
      expect(':');
      if (key == "descr") {
        header.descr = parseString();
        has_descr = true;
      } else if (key == "fortran_order") {
        header.fortran_order = parseBool();
        has_order = true;
      } else if (key == "shape") {
        header.shape = parseShape();
        has_shape = true;
      } else {
        fail(fmt::format("unknown header key '{}'", key));
      }
      skipSpace();
      if (peek() == ',') ++pos_;
    }
    if (!has_descr || !has_order || !has_shape) {
      fail("header lacks one of 'descr', 'fortran_order', 'shape'");
    }
    return header;
  }

 private:
  [[noreturn]] void fail(const std::string& why) const {
    throw InputError(fmt::format("{}: bad .npy header at character {}: {}", what_, pos_, why));
  }
  char peek() const { return pos_ < text_.size() ? text_[pos_] : '\0'; }
  void skipSpace() {
    while (pos_ < text_.size() && std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
  }
  void expect(char c) {
    skipSpace();
    if (peek() != c) fail(fmt::format("expected '{}'", c));
    ++pos_;
  }
  std::string parseString() {
    skipSpace();
    const char quote = peek();
    if (quote != '\'' && quote != '"') fail("expected a quoted string");
    const std::size_t end = text_.find(quote, pos_ + 1);
    if (end == std::string_view::npos) fail("unterminated string");
    std::string s(text_.substr(pos_ + 1, end - pos_ - 1));
    pos_ = end + 1;
    return s;
  }
  bool parseBool() {
    skipSpace();
    if (text_.substr(pos_, 4) == "True") {
      pos_ += 4;
      return true;
    }
    if (text_.substr(pos_, 5) == "False") {
      pos_ += 5;
      return false;
    }
    fail("expected True or False");
  }
  std::vector<std::size_t> parseShape() {
    std::vector<std::size_t> shape;
    expect('(');
    while (true) {
      skipSpace();
      if (peek() == ')') {
        ++pos_;
        return shape;
      }
      if (!std::isdigit(static_cast<unsigned char>(peek()))) fail("expected a dimension");
      std::size_t value = 0;
      while (std::isdigit(static_cast<unsigned char>(peek()))) {
        const std::size_t digit = static_cast<std::size_t>(peek() - '0');
        if (value > (std::numeric_limits<std::size_t>::max() - digit) / 10)
          fail("dimension overflows");
        value = value * 10 + digit;
        ++pos_;
      }
      shape.push_back(value);
      skipSpace();
      if (peek() == ',') ++pos_;
    }
  }

  std::string_view text_;
  const std::string& what_;
  std::size_t pos_ = 0;
};

struct Descr {
  DType dtype = DType::kFloat64;
  bool big_endian = false;
};

// numpy's type string: byte order ('<' little, '>' big, '=' native, '|' not applicable) and
// type code, e.g. '<f8', '>i4', '|u1'.
Descr parseDescr(const std::string& descr, const std::string& what) {
  if (descr == "|O" || descr == "O" || descr == "<O" || descr == ">O") {
    throw InputError(fmt::format(
        "{} is an object array (a pickled Python object such as a scipy sparse matrix), which "
        "cannot be read safely; convert it to a dense numeric array first, e.g. "
        "np.savez(out, key=np.asarray(m.todense(), dtype=np.float64))",
        what));
  }
  static constexpr std::pair<std::string_view, DType> kCodes[] = {
      {"f4", DType::kFloat32}, {"f8", DType::kFloat64}, {"i1", DType::kInt8},
      {"i2", DType::kInt16},   {"i4", DType::kInt32},   {"i8", DType::kInt64},
      {"u1", DType::kUInt8},   {"u2", DType::kUInt16},  {"u4", DType::kUInt32},
      {"u8", DType::kUInt64},  {"b1", DType::kBool}};
  const char order = descr.empty() ? '\0' : descr[0];
  const std::string_view code = std::string_view(descr).substr(descr.empty() ? 0 : 1);
  for (const auto& [name, dtype] : kCodes) {
    if (code != name) continue;
    const bool single = dtypeSize(dtype) == 1;
    if (order == '<' || order == '=' || (single && (order == '|' || order == '>')))
      return {dtype, false};
    if (order == '>') return {dtype, true};
  }
  throw InputError(
      fmt::format("{}: unsupported element type '{}' (supported: f4 f8 i1 i2 i4 i8 u1 u2 u4 u8 b1 "
                  "in either byte order, e.g. '<f8')",
                  what, descr));
}

void swapBytes(std::vector<std::byte>& bytes, std::size_t item) {
  for (std::size_t at = 0; at + item <= bytes.size(); at += item)
    std::reverse(bytes.begin() + static_cast<std::ptrdiff_t>(at),
                 bytes.begin() + static_cast<std::ptrdiff_t>(at + item));
}

std::size_t checkedElementCount(const std::vector<std::size_t>& shape, std::size_t item,
                                const std::string& what) {
  std::size_t count = 1;
  for (const std::size_t d : shape) {
    if (d != 0 && count > std::numeric_limits<std::size_t>::max() / d) {
      throw InputError(fmt::format("{}: shape is too large", what));
    }
    count *= d;
  }
  if (count != 0 && item > std::numeric_limits<std::size_t>::max() / count) {
    throw InputError(fmt::format("{}: shape is too large", what));
  }
  return count;
}

// Reorders Fortran-order bytes to C order.
std::vector<std::byte> fortranToC(const std::byte* src, const std::vector<std::size_t>& shape,
                                  std::size_t count, std::size_t item) {
  std::vector<std::byte> out(count * item);
  const std::size_t n = shape.size();
  std::vector<std::size_t> f_stride(n, 1), index(n, 0);
  for (std::size_t d = 1; d < n; ++d) f_stride[d] = f_stride[d - 1] * shape[d - 1];
  for (std::size_t c = 0; c < count; ++c) {
    std::size_t f = 0;
    for (std::size_t d = 0; d < n; ++d) f += index[d] * f_stride[d];
    std::memcpy(out.data() + c * item, src + f * item, item);
    for (std::size_t d = n; d-- > 0;) {  // advance the C-order index, last axis fastest
      if (++index[d] < shape[d]) break;
      index[d] = 0;
    }
  }
  return out;
}

template <typename Src, typename T>
void convertAll(const std::vector<std::byte>& bytes, std::vector<T>& out) {
  const std::size_t n = bytes.size() / sizeof(Src);
  out.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    Src v;
    std::memcpy(&v, bytes.data() + i * sizeof(Src), sizeof(Src));
    out[i] = static_cast<T>(v);
  }
}

template <typename T>
constexpr DType dtypeOf() {
  if constexpr (std::is_same_v<T, float>)
    return DType::kFloat32;
  else if constexpr (std::is_same_v<T, double>)
    return DType::kFloat64;
  else if constexpr (std::is_same_v<T, std::int32_t>)
    return DType::kInt32;
  else if constexpr (std::is_same_v<T, std::int64_t>)
    return DType::kInt64;
  else if constexpr (std::is_same_v<T, std::uint32_t>)
    return DType::kUInt32;
  else if constexpr (std::is_same_v<T, std::uint64_t>)
    return DType::kUInt64;
  else if constexpr (std::is_same_v<T, std::uint8_t>)
    return DType::kUInt8;
  else if constexpr (std::is_same_v<T, std::int8_t>)
    return DType::kInt8;
  else if constexpr (std::is_same_v<T, std::int16_t>)
    return DType::kInt16;
  else if constexpr (std::is_same_v<T, std::uint16_t>)
    return DType::kUInt16;
  else
    static_assert(sizeof(T) == 0, "unsupported npy element type");
}

}  // namespace

std::size_t dtypeSize(DType dtype) {
  switch (dtype) {
    case DType::kFloat32:
    case DType::kInt32:
    case DType::kUInt32:
      return 4;
    case DType::kFloat64:
    case DType::kInt64:
    case DType::kUInt64:
      return 8;
    case DType::kInt16:
    case DType::kUInt16:
      return 2;
    case DType::kUInt8:
    case DType::kInt8:
    case DType::kBool:
      return 1;
  }
  return 1;
}

const char* dtypeDescr(DType dtype) {
  switch (dtype) {
    case DType::kFloat32:
      return "<f4";
    case DType::kFloat64:
      return "<f8";
    case DType::kInt32:
      return "<i4";
    case DType::kInt64:
      return "<i8";
    case DType::kUInt32:
      return "<u4";
    case DType::kUInt64:
      return "<u8";
    case DType::kUInt8:
      return "|u1";
    case DType::kBool:
      return "|b1";
    case DType::kInt8:
      return "|i1";
    case DType::kInt16:
      return "<i2";
    case DType::kUInt16:
      return "<u2";
  }
  return "?";
}

std::size_t NpyArray::size() const {
  std::size_t n = 1;
  for (const std::size_t d : shape) n *= d;
  return n;
}

template <typename T>
std::vector<T> NpyArray::values() const {
  std::vector<T> out;
  switch (dtype) {
    case DType::kFloat32:
      convertAll<float>(bytes, out);
      break;
    case DType::kFloat64:
      convertAll<double>(bytes, out);
      break;
    case DType::kInt32:
      convertAll<std::int32_t>(bytes, out);
      break;
    case DType::kInt64:
      convertAll<std::int64_t>(bytes, out);
      break;
    case DType::kUInt32:
      convertAll<std::uint32_t>(bytes, out);
      break;
    case DType::kUInt64:
      convertAll<std::uint64_t>(bytes, out);
      break;
    case DType::kUInt8:
    case DType::kBool:
      convertAll<std::uint8_t>(bytes, out);
      break;
    case DType::kInt8:
      convertAll<std::int8_t>(bytes, out);
      break;
    case DType::kInt16:
      convertAll<std::int16_t>(bytes, out);
      break;
    case DType::kUInt16:
      convertAll<std::uint16_t>(bytes, out);
      break;
  }
  return out;
}

template <typename T>
NpyArray NpyArray::fromValues(std::vector<std::size_t> shape, const std::vector<T>& values) {
  NpyArray a;
  a.dtype = dtypeOf<T>();
  a.shape = std::move(shape);
  check(a.size() == values.size(), "NpyArray::fromValues: shape does not match the value count");
  a.bytes.resize(values.size() * sizeof(T));
  if (!values.empty()) std::memcpy(a.bytes.data(), values.data(), a.bytes.size());
  return a;
}

#define HMR_NPY_INSTANTIATE(T)                         \
  template std::vector<T> NpyArray::values<T>() const; \
  template NpyArray NpyArray::fromValues<T>(std::vector<std::size_t>, const std::vector<T>&);
HMR_NPY_INSTANTIATE(float)
HMR_NPY_INSTANTIATE(double)
HMR_NPY_INSTANTIATE(std::int32_t)
HMR_NPY_INSTANTIATE(std::int64_t)
HMR_NPY_INSTANTIATE(std::uint32_t)
HMR_NPY_INSTANTIATE(std::uint64_t)
HMR_NPY_INSTANTIATE(std::uint8_t)
HMR_NPY_INSTANTIATE(std::int8_t)
HMR_NPY_INSTANTIATE(std::int16_t)
HMR_NPY_INSTANTIATE(std::uint16_t)
#undef HMR_NPY_INSTANTIATE

NpyArray parseNpy(std::string_view data, const std::string& what) {
  if (data.size() < 10 || data.substr(0, 6) != kMagic) {
    throw InputError(fmt::format("{}: not an .npy array (missing the \\x93NUMPY magic)", what));
  }
  const auto major = static_cast<unsigned char>(data[6]);
  std::size_t header_len = 0, header_start = 0;
  if (major == 1) {
    header_len = static_cast<unsigned char>(data[8]) | (static_cast<unsigned char>(data[9]) << 8);
    header_start = 10;
  } else if (major == 2 || major == 3) {
    if (data.size() < 12) throw InputError(fmt::format("{}: truncated .npy header", what));
    for (int i = 3; i >= 0; --i)
      header_len = (header_len << 8) | static_cast<unsigned char>(data[8 + i]);
    header_start = 12;
  } else {
    throw InputError(fmt::format("{}: unsupported .npy format version {}", what, major));
  }
  if (header_len > data.size() - header_start) {
    throw InputError(fmt::format("{}: .npy header of {} bytes runs past the end ({} bytes)", what,
                                 header_len, data.size()));
  }
  const Header header = HeaderParser(data.substr(header_start, header_len), what).parse();
  NpyArray array;
  const Descr descr = parseDescr(header.descr, what);
  array.dtype = descr.dtype;
  array.shape = header.shape;
  const std::size_t item = dtypeSize(array.dtype);
  const std::size_t count = checkedElementCount(array.shape, item, what);
  const std::size_t offset = header_start + header_len;
  const std::size_t available = data.size() - offset;
  if (available < count * item) {
    throw InputError(
        fmt::format("{}: truncated data: shape needs {} bytes but {} remain after offset {}", what,
                    count * item, available, offset));
  }
  const auto* src = reinterpret_cast<const std::byte*>(data.data() + offset);
  if (header.fortran_order && array.shape.size() > 1) {
    array.bytes = fortranToC(src, array.shape, count, item);
  } else {
    array.bytes.assign(src, src + count * item);
  }
  if (descr.big_endian) swapBytes(array.bytes, item);
  return array;
}

NpyArray NpyArray::fromString(const std::string& ascii) {
  NpyArray a;
  a.unicode_chars = std::max<std::size_t>(1, ascii.size());
  a.bytes.assign(4 * a.unicode_chars, std::byte{0});
  for (std::size_t i = 0; i < ascii.size(); ++i) a.bytes[4 * i] = static_cast<std::byte>(ascii[i]);
  return a;
}

std::string serializeNpy(const NpyArray& array) {
  std::string shape;  // numpy's spelling: "()", "(3,)", "(3, 4)"
  for (std::size_t i = 0; i < array.shape.size(); ++i) {
    shape += (i > 0 ? ", " : "") + std::to_string(array.shape[i]);
  }
  if (array.shape.size() == 1) shape += ",";
  std::string dict = fmt::format("{{'descr': '{}', 'fortran_order': False, 'shape': ({}), }}",
                                 array.unicode_chars > 0 ? fmt::format("<U{}", array.unicode_chars)
                                                         : std::string(dtypeDescr(array.dtype)),
                                 shape);
  // Pad so that magic + version + length + header + '\n' is a multiple of 64 bytes.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict.push_back('\n');
  std::string out(kMagic);
  out.push_back('\x01');
  out.push_back('\x00');
  out.push_back(static_cast<char>(dict.size() & 0xff));
  out.push_back(static_cast<char>((dict.size() >> 8) & 0xff));
  out += dict;
  out.append(reinterpret_cast<const char*>(array.bytes.data()), array.bytes.size());
  return out;
}

}  // namespace hmr
