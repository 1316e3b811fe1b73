// The readers: the reader registry, sequences and boxes.
#include "readers_support.h"

namespace hmr {
namespace {

TEST(ReaderRegistry, ContentDecidesAndUnknownFilesListFormats) {
  test::TempDir dir;
  // A PLY under a .pcd name is still read as PLY.
  test::writeText(dir / "x.pcd",
                  "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
                  "property float z\nend_header\n1 2 3\n");
  EXPECT_EQ(registry().read(dir / "x.pcd").reader, "ply");
  test::writeText(dir / "notes.txt", "hello");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "notes.txt"), InputError,
                        "no reader recognises this file; known formats: ");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "notes.txt"), InputError, "las (.las)");
  test::writeText(dir / "empty.pcd", "");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "empty.pcd"), InputError,
                        "empty.pcd: the file is empty");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "missing.pcd"), InputError,
                        "missing.pcd: no such file");
}

TEST(ReaderRegistry, CloudsOverThePointLimitAreRefusedUpFront) {
  test::TempDir dir;
  ReadOptions small;
  small.max_points = 2;
  writeKittiScan(dir / "k.bin", {{{1, 2, 3, 0}}, {{1, 2, 3, 0}}, {{1, 2, 3, 0}}});
  HMR_EXPECT_THROW_WITH(registry().read(dir / "k.bin", small), InputError,
                        "k.bin: 3 points exceed the limit of 2 points");
  test::writeText(dir / "p.pcd", pcdHeader("3", "3", "ascii") + "1 2 3\n4 5 6\n7 8 9\n");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "p.pcd", small), InputError, "exceed the limit");
  test::writeText(dir / "l.las", test::lasFile(2, 0, 20, {{{0, 0, 0}}, {{0, 0, 0}}, {{0, 0, 0}}}));
  HMR_EXPECT_THROW_WITH(registry().read(dir / "l.las", small), InputError, "exceed the limit");
  // A 50 M-point header on a small file is refused without allocating anything.
  test::writeText(dir / "huge.pcd", pcdHeader("50000000", "50000000", "binary") + "xxxx");
  HMR_EXPECT_THROW_WITH(registry().read(dir / "huge.pcd"), InputError,
                        "50000000 points exceed the limit of 20000000");
}

TEST(Sequences, FoldersAreFramesInNaturalOrder) {
  test::TempDir dir;
  for (const char* name : {"frame10.pcd", "frame2.pcd", "frame1.bin", "readme.txt"})
    test::writeText(dir / name, "x");
  std::string layout;
  const auto frames = enumerateFrames(dir.path(), &layout);
  EXPECT_EQ(layout, "sequence");
  ASSERT_EQ(frames.size(), 3u);
  EXPECT_EQ(frames[0].id, "frame1");
  EXPECT_EQ(frames[1].id, "frame2");
  EXPECT_EQ(frames[2].id, "frame10");
  EXPECT_TRUE(naturalLess("a9", "a10"));
  EXPECT_FALSE(naturalLess("a010", "a9"));
  test::TempDir empty;
  HMR_EXPECT_THROW_WITH(enumerateFrames(empty.path()), InputError, "no readable frames");
}

TEST(Box3, JsonRoundTripsAndRefusesBadValues) {
  Box3 b;
  b.center = {1.5, -2, 0.25};
  b.size = {0.8, 0.6, 0};  // a flat box is still a box
  b.yaw = -0.3;
  const Box3 c = boxFromJson(boxToJson(b), "t");
  EXPECT_EQ(c.center, b.center);
  EXPECT_EQ(c.size, b.size);
  EXPECT_EQ(c.yaw, b.yaw);
  auto box = [](const char* text) { return boxFromJson(nlohmann::json::parse(text), "f"); };
  EXPECT_EQ(box(R"({"center": [0, 0, 0], "size": [1, 1, 1]})").yaw, 0.0);
  HMR_EXPECT_THROW_WITH(box(R"({"center": [0, 0], "size": [1, 1, 1]})"), InputError,
                        "f: box 'center' and 'size' must each hold 3 numbers");
  HMR_EXPECT_THROW_WITH(box(R"({"center": [0, 0, 0], "size": [1, 1, 1], "yaw": "a"})"), InputError,
                        "f: box (center [3], size [3], yaw): unexpected JSON");
  HMR_EXPECT_THROW_WITH(box(R"({"size": [1, 1, 1]})"), InputError, "unexpected JSON structure");
  HMR_EXPECT_THROW_WITH(box(R"({"center": [0, 0, 0], "size": [1, -1, 1]})"), InputError,
                        "f: box centre/size/yaw must be finite, sizes >= 0");
}

TEST(ReaderRegistry, BuiltinReadersAreRegisteredOnceInPluginOrder) {
  ReaderRegistry& r = builtinReaders();
  EXPECT_EQ(&builtinReaders(), &r);  // later calls add nothing
  EXPECT_EQ(&r, &ReaderRegistry::global());
  std::vector<std::string> readers, layouts;
  for (const auto& x : r.readers()) readers.push_back(x->name());
  for (const auto& x : r.layouts()) layouts.push_back(x->name());
  EXPECT_EQ(readers, (std::vector<std::string>{"pcd", "ply", "kitti", "las", "nuscenes"}));
  EXPECT_EQ(layouts, (std::vector<std::string>{"kitti", "hmr-scene", "human-m3", "lidarhuman26m",
                                               "waymo", "sloper4d", "sustechpoints"}));
  ReaderRegistry fresh;  // an empty registry of one's own gets the same
  EXPECT_TRUE(fresh.readers().empty());
  registerBuiltinReaders(fresh);
  EXPECT_EQ(fresh.readers().size(), readers.size());
  EXPECT_EQ(fresh.layouts().size(), layouts.size());
}

}  // namespace
}  // namespace hmr
