#pragma once
// What tests read from beside the checkout, never from the repository: the CC0 MakeHuman assets
// and their motion clips (../shared/makehuman, or $HMR_MAKEHUMAN_DIR when configuring) and the
// real scans (../shared/realdata). A clone without them builds; the tests that need them skip,
// saying what they need (the figures such tests check were measured on them).
#include <gtest/gtest.h>

#include <filesystem>

namespace hmr::test {

inline std::filesystem::path sharedAssetsDir() {
  return HMR_TEST_ASSETS;
}
inline std::filesystem::path sharedMotionsDir() {
  return sharedAssetsDir() / "motions";
}
inline bool haveSharedAssets() {
  std::error_code ec;
  return std::filesystem::is_regular_file(sharedAssetsDir() / "3dobjs" / "base.obj", ec);
}
inline bool haveSharedMotions() {
  std::error_code ec;
  return std::filesystem::is_directory(sharedMotionsDir(), ec);
}
// The real scans of ../shared/realdata (KITTI, nuScenes), beside the fixtures.
inline std::filesystem::path realDataDir() {
  return std::filesystem::path(HMR_TEST_FIXTURES).parent_path() / "realdata";
}
inline bool haveRealData() {
  std::error_code ec;
  return std::filesystem::is_directory(realDataDir(), ec);
}

}  // namespace hmr::test

// Skips the test, saying what it needs, when the shared MakeHuman assets or their motion clips
// are absent (the figures such tests check were measured on them).
#define HMR_SKIP_WITHOUT_SHARED_ASSETS()                                                          \
  if (!::hmr::test::haveSharedAssets())                                                           \
  GTEST_SKIP() << "needs the CC0 MakeHuman assets in " << ::hmr::test::sharedAssetsDir().string() \
               << " (../shared/makehuman beside the checkout, or $HMR_MAKEHUMAN_DIR when "        \
                  "configuring)"
#define HMR_SKIP_WITHOUT_SHARED_MOTIONS()                                                  \
  if (!::hmr::test::haveSharedMotions())                                                   \
  GTEST_SKIP() << "needs the motion clips in " << ::hmr::test::sharedMotionsDir().string() \
               << " (../shared/makehuman beside the checkout, or $HMR_MAKEHUMAN_DIR when " \
                  "configuring)"
// Skips the test when the real scans are absent.
#define HMR_SKIP_WITHOUT_REAL_DATA()                                                \
  if (!::hmr::test::haveRealData())                                                 \
  GTEST_SKIP() << "needs the real scans in " << ::hmr::test::realDataDir().string() \
               << " (kept beside the checkout in ../shared/realdata)"
