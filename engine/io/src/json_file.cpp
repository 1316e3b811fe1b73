#include "hmr/io/json_file.h"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"

namespace hmr {
namespace {

struct TooDeep {};

// min and max lie within +-2^53, where doubles are exact.
std::int64_t jsonInteger(const nlohmann::json& v, const std::string& where, std::int64_t min,
                         std::int64_t max) {
  if (v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    if (max >= 0 && u <= static_cast<std::uint64_t>(max)) return static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    const std::int64_t i = v.get<std::int64_t>();
    if (i >= min && i <= max) return i;
  } else if (v.is_number_float()) {
    const double d = v.get<double>();
    if (d != std::floor(d))
      throw InputError(fmt::format("{} must be an integer, found {}", where, d));
    if (d >= static_cast<double>(min) && d <= static_cast<double>(max))
      return static_cast<std::int64_t>(d);
  } else {
    throw InputError(fmt::format("{} must be an integer, found {}", where, v.type_name()));
  }
  throw InputError(fmt::format("{} = {} lies outside [{}, {}]", where, v.dump(), min, max));
}

}  // namespace

nlohmann::json readJsonFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open for reading", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  try {
    return nlohmann::json::parse(ss.str(), [](int depth, nlohmann::json::parse_event_t, auto&) {
      if (depth > kMaxJsonDepth) throw TooDeep{};
      return true;
    });
  } catch (const TooDeep&) {
    throw InputError(
        fmt::format("{}: JSON nested deeper than {} levels", path.string(), kMaxJsonDepth));
  } catch (const nlohmann::json::parse_error& e) {
    throw InputError(
        fmt::format("{}: invalid JSON at byte {}: {}", path.string(), e.byte, e.what()));
  } catch (const nlohmann::json::exception& e) {  // e.g. a number too large for a double
    throw InputError(fmt::format("{}: invalid JSON: {}", path.string(), e.what()));
  }
}

void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& value) {
  writeFileAtomically(path, value.dump(2) + "\n");
}

void withJsonErrors(const std::string& what, const std::function<void()>& read) {
  try {
    read();
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: unexpected JSON structure: {}", what, e.what()));
  }
}

int jsonInt(const nlohmann::json& v, const std::string& where) {
  return static_cast<int>(
      jsonInteger(v, where, std::numeric_limits<int>::min(), std::numeric_limits<int>::max()));
}

std::size_t jsonCount(const nlohmann::json& v, const std::string& where) {
  constexpr std::int64_t kMaxExact = std::int64_t{1} << 53;  // exact as a double too
  return static_cast<std::size_t>(jsonInteger(v, where, 0, kMaxExact));
}

int jsonInt(const nlohmann::json& object, const char* key, int fallback, const std::string& what) {
  if (!object.is_object() || !object.contains(key)) return fallback;
  return jsonInt(object.at(key), fmt::format("{}: key '{}'", what, key));
}

}  // namespace hmr
