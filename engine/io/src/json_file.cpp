#include "hmr/io/json_file.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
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

void rejectUnknownKeys(const nlohmann::json& object, const std::vector<std::string>& keys,
                       const std::string& what, const std::string& path) {
  if (!object.is_object()) return;
  for (const auto& item : object.items()) {
    if (std::find(keys.begin(), keys.end(), item.key()) != keys.end()) continue;
    throw InputError(fmt::format(
        "{}: unknown key '{}{}' (valid keys{}: {})", what, path.empty() ? "" : path + ".",
        item.key(), path.empty() ? "" : fmt::format(" in '{}'", path), fmt::join(keys, ", ")));
  }
}

namespace detail {

std::string jsonWhere(const std::string& what, const std::string& path) {
  return fmt::format("{}: key '{}'", what, path);
}

void jsonGet(const nlohmann::json& v, double& out, const std::string& where) {
  if (!v.is_number())
    throw InputError(fmt::format("{} must be a number, found {}", where, v.type_name()));
  out = v.get<double>();
}

void jsonGet(const nlohmann::json& v, bool& out, const std::string& where) {
  if (!v.is_boolean())
    throw InputError(fmt::format("{} must be true or false, found {}", where, v.type_name()));
  out = v.get<bool>();
}

void jsonGet(const nlohmann::json& v, std::string& out, const std::string& where) {
  if (!v.is_string())
    throw InputError(fmt::format("{} must be a string, found {}", where, v.type_name()));
  out = v.get<std::string>();
}

void jsonGet(const nlohmann::json& v, std::filesystem::path& out, const std::string& where) {
  std::string s;
  jsonGet(v, s, where);
  out = s;
}

std::int64_t jsonSigned(const nlohmann::json& v, const std::string& where, std::int64_t min,
                        std::int64_t max) {
  constexpr std::int64_t kMaxExact = std::int64_t{1} << 53;
  return jsonInteger(v, where, std::max(min, -kMaxExact), std::min(max, kMaxExact));
}

std::uint64_t jsonUnsigned(const nlohmann::json& v, const std::string& where, std::uint64_t max) {
  // Unsigned JSON integers are exact over the whole range; the others go through jsonInteger.
  if (v.is_number_unsigned() && v.get<std::uint64_t>() <= max) return v.get<std::uint64_t>();
  if (!v.is_number_unsigned()) {
    constexpr std::uint64_t kMaxExact = std::uint64_t{1} << 53;
    return static_cast<std::uint64_t>(
        jsonInteger(v, where, 0, static_cast<std::int64_t>(std::min(max, kMaxExact))));
  }
  throw InputError(fmt::format("{} = {} lies outside [0, {}]", where, v.dump(), max));
}

std::size_t jsonChoice(const nlohmann::json& v, const std::vector<std::string>& names,
                       const std::string& where) {
  const auto fail = [&](const std::string& found) {
    return InputError(
        fmt::format("{} must be one of {}, found {}", where, fmt::join(names, ", "), found));
  };
  if (!v.is_string()) throw fail(v.type_name());
  const auto it = std::find(names.begin(), names.end(), v.get<std::string>());
  if (it == names.end()) throw fail(fmt::format("'{}'", v.get<std::string>()));
  return static_cast<std::size_t>(it - names.begin());
}

void jsonPut(nlohmann::json& v, double x) {
  v = x;
}
void jsonPut(nlohmann::json& v, bool x) {
  v = x;
}
void jsonPut(nlohmann::json& v, const std::string& x) {
  v = x;
}
void jsonPut(nlohmann::json& v, const std::filesystem::path& x) {
  v = x.generic_string();
}
void jsonPutSigned(nlohmann::json& v, std::int64_t x) {
  v = x;
}
void jsonPutUnsigned(nlohmann::json& v, std::uint64_t x) {
  v = x;
}

void jsonMakeObject(nlohmann::json& object) {
  object = nlohmann::json::object();
}

nlohmann::json& jsonSlot(nlohmann::json& object, const std::string& key) {
  return object[key];
}

const nlohmann::json* jsonFind(const nlohmann::json& object, const std::string& key) {
  const auto it = object.find(key);
  return it == object.end() ? nullptr : &*it;
}

void jsonRequireObject(const nlohmann::json& v, const std::string& what, const std::string& path) {
  if (v.is_object()) return;
  if (path.empty())
    throw InputError(fmt::format("{}: expected a JSON object, found {}", what, v.type_name()));
  throw InputError(
      fmt::format("{} must be a JSON object, found {}", jsonWhere(what, path), v.type_name()));
}

}  // namespace detail

}  // namespace hmr
