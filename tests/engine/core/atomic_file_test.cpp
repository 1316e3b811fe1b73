#include "hmr/core/atomic_file.h"

#include <gtest/gtest.h>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

TEST(AtomicFile, WritesAndReplacesContent) {
  test::TempDir dir;
  const auto path = dir / "a.txt";
  writeFileAtomically(path, "first");
  EXPECT_EQ(test::readText(path), "first");
  writeFileAtomically(path, "second, longer");
  EXPECT_EQ(test::readText(path), "second, longer");
  // No temporary files are left behind.
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(AtomicFile, CreatesMissingFolders) {
  test::TempDir dir;
  const auto path = dir / "x/y/z.bin";
  writeFileAtomically(path, std::string("\0\1\2", 3));
  EXPECT_EQ(test::readText(path).size(), 3u);
}

TEST(AtomicFile, FailingWriterKeepsTheOldFile) {
  test::TempDir dir;
  const auto path = dir / "keep.txt";
  writeFileAtomically(path, "old");
  EXPECT_THROW(writeFileAtomically(path,
                                   [](const std::filesystem::path& temp) {
                                     test::writeText(temp, "half");
                                     throw IoError("disk full");
                                   }),
               IoError);
  EXPECT_EQ(test::readText(path), "old");
  int files = 0;
  for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(dir.path())) ++files;
  EXPECT_EQ(files, 1);
}

TEST(AtomicFile, UnwritablePlaceIsAnIoError) {
  test::TempDir dir;
  test::writeText(dir / "file", "x");
  // A regular file where a folder is needed.
  EXPECT_THROW(writeFileAtomically(dir / "file/inside.txt", "y"), IoError);
}

}  // namespace
}  // namespace hmr
