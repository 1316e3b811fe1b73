#include "hmr/io/npy.h"

#include <fmt/format.h>
#include <gtest/gtest.h>
#include <zip.h>

#include <algorithm>
#include <cstring>
#include <map>
#include <set>

#include "fixtures.h"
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
  check(std::vector<std::int8_t>{-128, 2, 3, 4, 5, 127});
  check(std::vector<std::int16_t>{-32768, 2, 3, 4, 5, 32767});
  check(std::vector<std::uint16_t>{1, 2, 3, 4, 5, 65535});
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

TEST(Npy, ReadsBigEndian) {
  const NpyArray a = parseNpy(rawNpy("{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }",
                                     std::string("\x00\x00\x01\x02\xff\xff\xff\xfe", 8)),
                              "t");
  EXPECT_EQ(a.dtype, DType::kInt32);
  EXPECT_EQ(a.values<std::int64_t>(), (std::vector<std::int64_t>{258, -2}));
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
      parseNpy(rawNpy("{'descr': '<U1', 'fortran_order': False, 'shape': (2,), }", "12345678"),
               "t"),
      InputError, "unsupported element type '<U1'");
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

TEST(Npz, KeyFilterSkipsOtherEntriesUnparsed) {
  test::TempDir dir;
  NpzArchive a;
  a["junk"] = NpyArray::fromValues<float>({2}, {3, 4});
  a["keep"] = NpyArray::fromValues<double>({2}, {1, 2});
  writeNpz(dir / "b.npz", a, false);
  // Turn the skipped entry ('junk', stored first) into a pickled object array: a filtered read
  // must not look at it.
  std::string bytes = test::readText(dir / "b.npz");
  bytes.replace(bytes.find("'descr': '<f4'"), 14, "'descr': '|O' ");
  test::writeText(dir / "b.npz", bytes);
  EXPECT_THROW(readNpz(dir / "b.npz"), InputError);
  const NpzArchive b = readNpz(dir / "b.npz", [](const std::string& key) { return key == "keep"; });
  ASSERT_EQ(b.size(), 1u);
  EXPECT_EQ(b.at("keep").values<double>(), (std::vector<double>{1, 2}));
  HMR_EXPECT_THROW_WITH(requireKey(b, "junk", "b.npz", "a test archive has keep"), InputError,
                        "b.npz: missing key 'junk' (a test archive has keep)");
}

// ---- Files written by numpy (../shared/fixtures/npz-from-numpy, see its expected.json) ----

TEST(NpzFromNumpy, EveryFixtureReadsAsExpectedJsonSays) {
  HMR_LOAD_FIXTURES_OR_SKIP(expected, "npz-from-numpy");
  const std::filesystem::path dir = test::fixtureDir("npz-from-numpy");
  std::set<std::string> tested;
  auto only = [](std::string key) {
    return NpzKeyFilter([key](const std::string& k) { return k == key; });
  };
  {  // SMPL layout, stored and deflated: the arrays numpy wrote, in their own dtypes.
    tested.insert("smpl_layout_stored.npz");
    tested.insert("smpl_layout_deflated.npz");
    const NpzArchive stored = readNpz(dir / "smpl_layout_stored.npz");
    const NpzArchive deflated = readNpz(dir / "smpl_layout_deflated.npz");
    const std::map<std::string, std::pair<DType, std::vector<std::size_t>>> layout = {
        {"v_template", {DType::kFloat64, {40, 3}}},   {"f", {DType::kUInt32, {60, 3}}},
        {"kintree_table", {DType::kInt64, {2, 24}}},  {"J_regressor", {DType::kFloat64, {24, 40}}},
        {"weights", {DType::kFloat32, {40, 24}}},     {"shapedirs", {DType::kFloat64, {40, 3, 10}}},
        {"posedirs", {DType::kFloat64, {40, 3, 207}}}};
    ASSERT_EQ(stored.size(), layout.size());
    for (const auto& [key, want] : layout) {
      SCOPED_TRACE(key);
      ASSERT_EQ(stored.count(key), 1u);
      EXPECT_EQ(stored.at(key).dtype, want.first);
      EXPECT_EQ(stored.at(key).shape, want.second);
      EXPECT_EQ(deflated.at(key).dtype, want.first);
      EXPECT_EQ(deflated.at(key).shape, want.second);
      EXPECT_EQ(deflated.at(key).bytes, stored.at(key).bytes);
    }
    const auto kin = stored.at("kintree_table").values<std::int64_t>();
    EXPECT_EQ(kin[0], 4294967295);  // the root's parent, as SMPL files write it
    for (int k = 0; k < 24; ++k) EXPECT_EQ(kin[static_cast<std::size_t>(24 + k)], k);
    const auto faces = stored.at("f").values<std::int64_t>();
    EXPECT_LT(*std::max_element(faces.begin(), faces.end()), 40);
    // Weights rows sum to 1 (as float32).
    const auto w = stored.at("weights").values<double>();
    for (std::size_t v = 0; v < 40; ++v) {
      double sum = 0;
      for (std::size_t j = 0; j < 24; ++j) sum += w[v * 24 + j];
      EXPECT_NEAR(sum, 1.0, 1e-5) << v;
    }
  }
  {  // With the extra keys of SMPL+H / SMPL-X files: strings refused by name, the rest read.
     // Its shapedirs is in Fortran order: read, it equals the C-order one of the stored file.
    tested.insert("smpl_layout_with_extras.npz");
    const std::filesystem::path file = dir / "smpl_layout_with_extras.npz";
    const NpzArchive stored = readNpz(dir / "smpl_layout_stored.npz");
    HMR_EXPECT_THROW_WITH(readNpz(file), InputError,
                          "key 'bs_style': unsupported element type '<U3'");
    for (const char* key : {"bs_style", "bs_type", "gender"}) {
      HMR_EXPECT_THROW_WITH(readNpz(file, only(key)), InputError,
                            fmt::format("key '{}': unsupported element type '<U", key));
    }
    const NpzArchive numeric = readNpz(file, [](const std::string& key) {
      return key != "bs_style" && key != "bs_type" && key != "gender";
    });
    EXPECT_EQ(numeric.size(), 12u);
    for (const auto& [key, array] : stored) {
      SCOPED_TRACE(key);
      EXPECT_EQ(numeric.at(key).shape, array.shape);
      EXPECT_EQ(numeric.at(key).values<double>(), array.values<double>());
    }
    EXPECT_EQ(numeric.at("shapedirs_fortran").shape, (std::vector<std::size_t>{40, 3, 10}));
    EXPECT_EQ(numeric.at("vert_sym_idxs").shape, std::vector<std::size_t>{40});
    EXPECT_EQ(numeric.at("J").shape, (std::vector<std::size_t>{24, 3}));
    EXPECT_EQ(numeric.at("hands_meanl").shape, std::vector<std::size_t>{45});
    EXPECT_EQ(numeric.at("hands_componentsl").shape, (std::vector<std::size_t>{45, 45}));
  }
  {  // Assorted dtypes: each read with numpy's values, or refused naming the key and dtype.
    tested.insert("dtypes.npz");
    const std::filesystem::path file = dir / "dtypes.npz";
    auto read = [&](const char* key) { return readNpz(file, only(key)).at(key); };
    EXPECT_EQ(read("f4").shape, (std::vector<std::size_t>{2, 3}));
    EXPECT_EQ(read("f4").values<float>(), (std::vector<float>{0, 1, 2, 3, 4, 5}));
    EXPECT_EQ(read("f8_big_endian").values<double>(), (std::vector<double>{0, 1, 2}));
    EXPECT_EQ(read("i2").values<std::int64_t>(), (std::vector<std::int64_t>{0, 1, 2, 3}));
    EXPECT_EQ(read("u1").values<std::int64_t>(), (std::vector<std::int64_t>{0, 1, 2, 3, 4}));
    EXPECT_EQ(read("b1").dtype, DType::kBool);
    EXPECT_EQ(read("b1").values<std::int64_t>(), (std::vector<std::int64_t>{1, 0}));
    EXPECT_TRUE(read("scalar").shape.empty());
    EXPECT_EQ(read("scalar").values<double>(), std::vector<double>{2.5});
    EXPECT_EQ(read("empty").shape, (std::vector<std::size_t>{0, 3}));
    EXPECT_TRUE(read("empty").values<float>().empty());
    EXPECT_EQ(read("f8_fortran").shape, (std::vector<std::size_t>{2, 3}));
    EXPECT_EQ(read("f8_fortran").values<double>(), (std::vector<double>{0, 1, 2, 3, 4, 5}));
    HMR_EXPECT_THROW_WITH(read("unicode"), InputError,
                          "dtypes.npz, key 'unicode': unsupported element type '<U2'");
    EXPECT_EQ(readNpz(file, [](const std::string& k) { return k != "unicode"; }).size(), 8u);
  }
  {  // A pickled object array: refused naming the key, never unpickled.
    tested.insert("object_array.npz");
    HMR_EXPECT_THROW_WITH(readNpz(dir / "object_array.npz"), InputError,
                          "object_array.npz, key 'ragged' is an object array");
  }
  std::set<std::string> listed;
  for (const auto& [name, what] : expected.items()) listed.insert(name);
  EXPECT_EQ(tested, listed) << "every fixture in expected.json is checked here";
}

// A 0-d unicode string (AMASS's "gender") is written byte for byte as numpy wrote the "gender"
// entry of the SMPL+H-style fixture.
TEST(NpzFromNumpy, UnicodeStringsAreWrittenAsNumpyWritesThem) {
  HMR_LOAD_FIXTURES_OR_SKIP(expected, "npz-from-numpy");
  (void)expected;
  const std::filesystem::path file =
      test::fixtureDir("npz-from-numpy") / "smpl_layout_with_extras.npz";
  int error = 0;
  zip_t* zip = zip_open(file.c_str(), ZIP_RDONLY, &error);
  ASSERT_NE(zip, nullptr) << file;
  zip_stat_t st;
  ASSERT_EQ(zip_stat(zip, "gender.npy", 0, &st), 0);
  std::string numpy_bytes(static_cast<std::size_t>(st.size), '\0');
  zip_file_t* entry = zip_fopen(zip, "gender.npy", 0);
  ASSERT_NE(entry, nullptr);
  ASSERT_EQ(zip_fread(entry, numpy_bytes.data(), st.size), static_cast<zip_int64_t>(st.size));
  zip_fclose(entry);
  zip_close(zip);
  // The value: the UTF-32LE characters after the header.
  const std::size_t header = 10 + (static_cast<unsigned char>(numpy_bytes[8]) |
                                   static_cast<unsigned char>(numpy_bytes[9]) << 8);
  std::string value;
  for (std::size_t i = header; i + 3 < numpy_bytes.size(); i += 4)
    if (numpy_bytes[i] != '\0') value.push_back(numpy_bytes[i]);
  ASSERT_FALSE(value.empty());
  EXPECT_EQ(serializeNpy(NpyArray::fromString(value)), numpy_bytes) << value;
}
}  // namespace
}  // namespace hmr
