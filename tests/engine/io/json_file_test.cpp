#include "hmr/io/json_file.h"

#include <gtest/gtest.h>

#include <limits>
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

struct Toy {
  enum class Kind { kA, kB };
  struct Inner {
    int n = 1;
    bool operator==(const Inner&) const = default;
  };
  double x = 0.5;
  std::uint64_t seed = 1;
  std::string name = "toy";
  Kind kind = Kind::kA;
  Inner inner;
  bool operator==(const Toy&) const = default;
  std::string Check() const { return OptionCheck().require(x >= 0, "x", "be >= 0", x).problem(); }
};

const JsonFields<Toy>& toyFields() {
  static const JsonFields<Toy> fields =
      JsonFields<Toy>()
          .add("x", &Toy::x)
          .add("seed", &Toy::seed)
          .add("name", &Toy::name)
          .addEnum("kind", &Toy::kind, {{Toy::Kind::kA, "a"}, {Toy::Kind::kB, "b"}})
          .addObject("inner", &Toy::inner, JsonFields<Toy::Inner>().add("n", &Toy::Inner::n))
          .addCustom("double_x", {},  // read only: an alternative input form
                     [](const nlohmann::json& v, Toy& t, const std::string& what,
                        const std::string& path) {
                       detail::jsonGet(v, t.x, detail::jsonWhere(what, path));
                       t.x *= 2;
                     });
  return fields;
}

TEST(JsonFields, WritesEveryFieldAndReadsThemBack) {
  Toy t;
  t.x = 2.25;
  t.seed = std::numeric_limits<std::uint64_t>::max();
  t.name = "other";
  t.kind = Toy::Kind::kB;
  t.inner.n = -3;
  nlohmann::json j;
  toyFields().write(t, j);
  EXPECT_EQ(j, nlohmann::json::parse(R"({"x": 2.25, "seed": 18446744073709551615, "name": "other",
                                         "kind": "b", "inner": {"n": -3}})"));
  EXPECT_TRUE(readOptionsJson(toyFields(), nlohmann::json::parse(j.dump()), "t.json") == t);
  EXPECT_EQ(readOptionsJson(toyFields(), {{"double_x", 2}}, "t.json").x, 4);
}

TEST(JsonFields, RefusesUnknownKeysWrongTypesAndInvalidValues) {
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"y", 1}}, "t.json"), InputError,
                        "t.json: unknown key 'y' (valid keys: x, seed, name, kind, inner, "
                        "double_x)");
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"inner", {{"m", 1}}}}, "t.json"), InputError,
                        "t.json: unknown key 'inner.m' (valid keys in 'inner': n)");
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"inner", {{"n", true}}}}, "t.json"),
                        InputError, "t.json: key 'inner.n' must be an integer, found boolean");
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"seed", -1}}, "t.json"), InputError,
                        "t.json: key 'seed' = -1 lies outside [0,");
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"name", 3}}, "t.json"), InputError,
                        "t.json: key 'name' must be a string, found number");
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"kind", "c"}}, "t.json"), InputError,
                        "t.json: key 'kind' must be one of a, b, found 'c'");
  HMR_EXPECT_THROW_WITH(readOptionsJson(toyFields(), {{"x", -1}}, "t.json"), InputError,
                        "t.json: x must be >= 0 (got -1)");
}

}  // namespace
}  // namespace hmr
