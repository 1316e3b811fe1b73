#include "hmr/io/json_file.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

TEST(JsonFile, RoundTrips) {
  test::TempDir dir;
  writeJsonFile(dir / "a.json", nlohmann::json{{"x", 1}, {"y", {1, 2}}});
  EXPECT_EQ(readJsonFile(dir / "a.json")["y"][1], 2);
}

TEST(JsonFile, SyntaxErrorsNameFileAndOffset) {
  test::TempDir dir;
  test::writeText(dir / "bad.json", "{\"x\": [1, 2,, 3]}");
  HMR_EXPECT_THROW_WITH(readJsonFile(dir / "bad.json"), InputError,
                        "bad.json: invalid JSON at byte 13");
  HMR_EXPECT_THROW_WITH(readJsonFile(dir / "none.json"), InputError, "none.json: cannot open");
  test::writeText(dir / "empty.json", "");
  HMR_EXPECT_THROW_WITH(readJsonFile(dir / "empty.json"), InputError, "empty.json: invalid JSON");
}

}  // namespace
}  // namespace hmr
