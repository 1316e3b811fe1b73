#pragma once
// Files written by other tools (numpy, PDAL) that readers must read as those tools do. They live
// beside the checkout in ../shared/fixtures/<set>/ (HMR_TEST_FIXTURES from CMake), each set with
// an expected.json computed independently of this project; they are not copied into the
// repository. Tests skip, saying why, when the folder is absent.
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "hmr/io/json_file.h"

namespace hmr::test {

inline std::filesystem::path fixtureDir(const std::string& set) {
  return std::filesystem::path(HMR_TEST_FIXTURES) / set;
}

// expected.json of a fixture set, or null when the set is not there.
inline nlohmann::json fixtureExpectations(const std::string& set) {
  const std::filesystem::path file = fixtureDir(set) / "expected.json";
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return nullptr;
  return readJsonFile(file);
}

}  // namespace hmr::test

// Loads `set`'s expected.json into `var`, or skips the test when the fixtures are absent.
#define HMR_LOAD_FIXTURES_OR_SKIP(var, set)                                                 \
  const nlohmann::json var = ::hmr::test::fixtureExpectations(set);                         \
  if (var.is_null())                                                                        \
  GTEST_SKIP() << "fixtures " << ::hmr::test::fixtureDir(set).string()                      \
               << " are absent (files written by other tools, kept beside the checkout in " \
                  "../shared/fixtures)"
