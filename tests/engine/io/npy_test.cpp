#include "hmr/io/npy.h"

#include <gtest/gtest.h>

#include <cstring>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

// An .npy file (format 1.0) with the given header dict and raw data bytes.
std::string rawNpy(const std::string& dict, const std::string& data) {
  std::string header = dict;
  while ((10 + header.size() + 1) % 64 != 0) header.push_back(' ');
  header.push_back('\n');
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  out += static_cast<char>(header.size() & 0xff);
  out += static_cast<char>(header.size() >> 8);
  return out + header + data;
}

template <typename T>
std::string bytesOf(const std::vector<T>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

TEST(Npy, RoundTripsEveryType) {
  const auto check = [](auto values) {
    using T = typename decltype(values)::value_type;
    const NpyArray a = NpyArray::fromValues<T>({2, 3}, values);
    const NpyArray b = parseNpy(serializeNpy(a), "test");
    EXPECT_EQ(b.dtype, a.dtype);
    EXPECT_EQ(b.shape, (std::vector<std::size_t>{2, 3}));
    EXPECT_EQ(b.values<T>(), values);
  };
  check(std::vector<float>{1.5f, -2, 3, 4, 5, 6});
  check(std::vector<double>{1e-300, -2, 3, 4, 5, 6e300});
  check(std::vector<std::int32_t>{-1, 2, 3, 4, 5, 1 << 30});
  check(std::vector<std::int64_t>{-1, 2, 3, 4, 5, std::int64_t{1} << 40});
  check(std::vector<std::uint32_t>{4294967295u, 2, 3, 4, 5, 6});
  check(std::vector<std::uint64_t>{1, 2, 3, 4, 5, 6});
  check(std::vector<std::uint8_t>{1, 2, 3, 4, 5, 255});
}

TEST(Npy, OneDimensionalAndScalarShapes) {
  const NpyArray v = parseNpy(serializeNpy(NpyArray::fromValues<double>({3}, {1, 2, 3})), "t");
  EXPECT_EQ(v.shape, std::vector<std::size_t>{3});
  const NpyArray s = parseNpy(serializeNpy(NpyArray::fromValues<double>({}, {7})), "t");
  EXPECT_TRUE(s.shape.empty());
  EXPECT_EQ(s.values<double>(), std::vector<double>{7});
}

TEST(Npy, ConvertsBetweenTypes) {
  const NpyArray a = NpyArray::fromValues<std::uint32_t>({2}, {4294967295u, 7});
  EXPECT_EQ(a.values<std::int64_t>(), (std::vector<std::int64_t>{4294967295LL, 7}));
  EXPECT_EQ(a.values<double>()[1], 7.0);
}

TEST(Npy, ReadsFortranOrder) {
  // The 2x3 matrix [[1,2,3],[4,5,6]] stored column by column.
  const std::string data = bytesOf(std::vector<double>{1, 4, 2, 5, 3, 6});
  const NpyArray a =
      parseNpy(rawNpy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }", data), "t");
  EXPECT_EQ(a.values<double>(), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // 3-d: element (i, j, k) of a (2, 2, 2) array has value 100 i + 10 j + k.
  std::vector<double> f;
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 2; ++j)
      for (int i = 0; i < 2; ++i) f.push_back(100 * i + 10 * j + k);
  const NpyArray b = parseNpy(
      rawNpy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 2, 2), }", bytesOf(f)), "t");
  EXPECT_EQ(b.values<double>(), (std::vector<double>{0, 1, 10, 11, 100, 101, 110, 111}));
}

TEST(Npy, ReadsVersion2Headers) {
  std::string npy = serializeNpy(NpyArray::fromValues<float>({2}, {1, 2}));
  // Rewrite as format 2.0: 4-byte header length.
  const std::size_t len =
      static_cast<unsigned char>(npy[8]) | (static_cast<unsigned char>(npy[9]) << 8);
  std::string v2 = npy.substr(0, 6) + std::string("\x02\x00", 2);
  const std::uint32_t len32 = static_cast<std::uint32_t>(len);
  v2.append(reinterpret_cast<const char*>(&len32), 4);
  v2 += npy.substr(10);
  EXPECT_EQ(parseNpy(v2, "t").values<float>(), (std::vector<float>{1, 2}));
}

TEST(Npy, RejectsBadInputWithClearMessages) {
  HMR_EXPECT_THROW_WITH(parseNpy("hello world", "f.npz, key 'x'"), InputError,
                        "f.npz, key 'x': not an .npy");
  HMR_EXPECT_THROW_WITH(
      parseNpy(rawNpy("{'descr': '|O', 'fortran_order': False, 'shape': (1,), }", "12345678"),
               "m.npz, key 'J_regressor'"),
      InputError, "key 'J_regressor' is an object array");
  HMR_EXPECT_THROW_WITH(
      parseNpy(rawNpy("{'descr': '>f8', 'fortran_order': False, 'shape': (1,), }", "12345678"),
               "t"),
      InputError, "unsupported element type '>f8'");
  HMR_EXPECT_THROW_WITH(
      parseNpy(rawNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (10,), }", "1234"), "t"),
      InputError, "truncated data");
  HMR_EXPECT_THROW_WITH(parseNpy(rawNpy("{'descr': '<f8', 'shape': (1,), }", "12345678"), "t"),
                        InputError, "lacks one of");
  HMR_EXPECT_THROW_WITH(
      parseNpy(rawNpy("{'descr': '<f8', 'fortran_order': Maybe, 'shape': (1,), }", ""), "t"),
      InputError, "expected True or False");
  HMR_EXPECT_THROW_WITH(
      parseNpy(
          rawNpy("{'descr': '<f8', 'fortran_order': False, 'shape': (99999999999999999999,), }",
                 ""),
          "t"),
      InputError, "overflows");
  HMR_EXPECT_THROW_WITH(parseNpy(rawNpy("{'descr': '<f8', 'fortran_order': False, 'shape': "
                                        "(4294967296, 4294967296, 4294967296), }",
                                        ""),
                                 "t"),
                        InputError, "too large");
  std::string lying = serializeNpy(NpyArray::fromValues<float>({1}, {1}));
  lying[8] = '\xff';
  lying[9] = '\x7f';
  HMR_EXPECT_THROW_WITH(parseNpy(lying, "t"), InputError, "runs past the end");
}

TEST(Npz, RoundTripsStoredAndDeflated) {
  test::TempDir dir;
  NpzArchive a;
  a["v"] = NpyArray::fromValues<double>({2, 2}, {1, 2, 3, 4});
  a["f"] = NpyArray::fromValues<std::int32_t>({3}, {7, 8, 9});
  for (const bool compress : {false, true}) {
    const auto path = dir / (compress ? "c.npz" : "s.npz");
    writeNpz(path, a, compress);
    const NpzArchive b = readNpz(path);
    ASSERT_EQ(b.size(), 2u);
    EXPECT_EQ(b.at("v").values<double>(), (std::vector<double>{1, 2, 3, 4}));
    EXPECT_EQ(b.at("f").values<std::int32_t>(), (std::vector<std::int32_t>{7, 8, 9}));
  }
}

TEST(Npz, DeflatedIsSmallerForRepetitiveData) {
  test::TempDir dir;
  NpzArchive a;
  a["zeros"] = NpyArray::fromValues<double>({10000}, std::vector<double>(10000, 0.0));
  writeNpz(dir / "s.npz", a, false);
  writeNpz(dir / "c.npz", a, true);
  EXPECT_LT(std::filesystem::file_size(dir / "c.npz") * 10,
            std::filesystem::file_size(dir / "s.npz"));
}

TEST(Npz, BadFilesNameTheFile) {
  test::TempDir dir;
  HMR_EXPECT_THROW_WITH(readNpz(dir / "missing.npz"), InputError, "missing.npz: no such file");
  test::writeText(dir / "text.npz", "this is not a zip archive");
  HMR_EXPECT_THROW_WITH(readNpz(dir / "text.npz"), InputError, "text.npz: not a readable .npz");
  NpzArchive a;
  a["big"] = NpyArray::fromValues<double>({5000}, std::vector<double>(5000, 1.5));
  writeNpz(dir / "ok.npz", a, true);
  const std::string bytes = test::readText(dir / "ok.npz");
  test::writeText(dir / "cut.npz", bytes.substr(0, bytes.size() / 2));
  EXPECT_THROW(readNpz(dir / "cut.npz"), InputError);
  HMR_EXPECT_THROW_WITH(readNpz(dir / "ok.npz", 1000), InputError, "exceeds the limit");
  test::writeText(dir / "empty.npz", "");
  EXPECT_THROW(readNpz(dir / "empty.npz"), InputError);
}

}  // namespace
}  // namespace hmr
