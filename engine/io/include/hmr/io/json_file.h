#pragma once
// JSON files and checked values. readJsonFile throws hmr::InputError naming the file and the
// byte offset of a syntax error, and refuses nesting deeper than kMaxJsonDepth (recursive
// readers, and nlohmann's own copy and dump, would otherwise overflow the stack);
// writeJsonFile writes atomically (hmr::IoError on failure).
//
// The integer readers check the range: get<int>() on a JSON number such as 1e300 is undefined
// behaviour. `where` names the value in the message ("file: person 3: key 'id'").
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hmr/core/error.h"

namespace hmr {

inline constexpr int kMaxJsonDepth = 64;

nlohmann::json readJsonFile(const std::filesystem::path& path);
void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& value);

// Runs `read`, turning nlohmann's errors for a value of the wrong type or a missing key into
// hmr::InputError "<what>: unexpected JSON structure: <detail>" (hmr::InputError passes as is).
void withJsonErrors(const std::string& what, const std::function<void()>& read);

// An integral JSON number (an integral float such as 3.0 counts) within the type's range.
int jsonInt(const nlohmann::json& v, const std::string& where);
std::size_t jsonCount(const nlohmann::json& v, const std::string& where);  // 0 .. 2^53
// An optional integer key of an object: `fallback` when the key is absent.
int jsonInt(const nlohmann::json& object, const char* key, int fallback, const std::string& what);

// Throws InputError "<what>: unknown key '<path>.<key>' (valid keys: ...)" when the object holds
// a key not in `keys` (`path` names the object within the file; empty for the top level).
void rejectUnknownKeys(const nlohmann::json& object, const std::vector<std::string>& keys,
                       const std::string& what, const std::string& path = {});

namespace detail {
// The conversions JsonFields uses; `where` names the value ("file: key 'fit.rounds'").
std::string jsonWhere(const std::string& what, const std::string& path);
void jsonGet(const nlohmann::json& v, double& out, const std::string& where);
void jsonGet(const nlohmann::json& v, bool& out, const std::string& where);
void jsonGet(const nlohmann::json& v, std::string& out, const std::string& where);
void jsonGet(const nlohmann::json& v, std::filesystem::path& out, const std::string& where);
std::int64_t jsonSigned(const nlohmann::json& v, const std::string& where, std::int64_t min,
                        std::int64_t max);
std::uint64_t jsonUnsigned(const nlohmann::json& v, const std::string& where, std::uint64_t max);
// The index of the string `v` in `names`.
std::size_t jsonChoice(const nlohmann::json& v, const std::vector<std::string>& names,
                       const std::string& where);
void jsonPut(nlohmann::json& v, double x);
void jsonPut(nlohmann::json& v, bool x);
void jsonPut(nlohmann::json& v, const std::string& x);
void jsonPut(nlohmann::json& v, const std::filesystem::path& x);
void jsonPutSigned(nlohmann::json& v, std::int64_t x);
void jsonPutUnsigned(nlohmann::json& v, std::uint64_t x);

template <class I>
requires(std::is_integral_v<I> && !std::is_same_v<I, bool>) void jsonGet(const nlohmann::json& v,
                                                                         I& out,
                                                                         const std::string& where) {
  if constexpr (std::is_signed_v<I>) {
    out = static_cast<I>(
        jsonSigned(v, where, std::numeric_limits<I>::min(), std::numeric_limits<I>::max()));
  } else {
    out = static_cast<I>(jsonUnsigned(v, where, std::numeric_limits<I>::max()));
  }
}
template <class I>
requires(std::is_integral_v<I> && !std::is_same_v<I, bool>) void jsonPut(nlohmann::json& v, I x) {
  if constexpr (std::is_signed_v<I>) {
    jsonPutSigned(v, x);
  } else {
    jsonPutUnsigned(v, x);
  }
}

// Makes `object` an empty JSON object; the value of `key` in it; the value of `key` or null.
void jsonMakeObject(nlohmann::json& object);
nlohmann::json& jsonSlot(nlohmann::json& object, const std::string& key);
const nlohmann::json* jsonFind(const nlohmann::json& object, const std::string& key);
// Throws InputError naming `path` unless `v` is a JSON object.
void jsonRequireObject(const nlohmann::json& v, const std::string& what, const std::string& path);
}  // namespace detail

// A struct's JSON form (an object), each member listed once with its key:
//   const JsonFields<FitOptions>& fitFields() {
//     static const JsonFields<FitOptions> fields =
//         JsonFields<FitOptions>()
//             .add("rounds", &FitOptions::rounds)
//             .addEnum("finder", &FitOptions::finder, {{Finder::kBoxes, "boxes"}, ...})
//             .addObject("localize", &FitOptions::localize, localizeFields());
//     return fields;
//   }
// Members: numbers, integers (range-checked), bools, strings and paths (add); enums, as one of
// their names (addEnum); nested structs, as JSON objects (addObject); anything else with its own
// write and read (addCustom; a field without `write` is read only, an alternative input form).
// write() sets every field. read() changes only the members whose keys are present and throws
// hmr::InputError naming `what` and the key ("run.json: key 'fit.rounds' must be an integer,
// found string") for a value of the wrong type, and for an unknown key, listing the valid ones.
// readOptionsJson() reads an options struct: from its defaults, then Check() (hmr/core/error.h).
template <class T>
class JsonFields {
 public:
  using Write = std::function<void(const T& object, nlohmann::json& value)>;
  // `path` names the key within the file ("fit.rounds"), for messages.
  using Read = std::function<void(const nlohmann::json& value, T& object, const std::string& what,
                                  const std::string& path)>;

  JsonFields& addCustom(std::string key, Write write, Read read) {
    fields_.push_back({std::move(key), std::move(write), std::move(read)});
    return *this;
  }
  template <class V>
  JsonFields& add(std::string key, V T::*member) {
    return addCustom(
        std::move(key), [member](const T& t, nlohmann::json& v) { detail::jsonPut(v, t.*member); },
        [member](const nlohmann::json& v, T& t, const std::string& what, const std::string& path) {
          detail::jsonGet(v, t.*member, detail::jsonWhere(what, path));
        });
  }
  template <class E>
  JsonFields& addEnum(std::string key, E T::*member, std::vector<std::pair<E, std::string>> names) {
    return addCustom(
        std::move(key),
        [member, names](const T& t, nlohmann::json& v) {
          for (const auto& [value, name] : names) {
            if (value == t.*member) return detail::jsonPut(v, name);
          }
          throw InvariantError("JsonFields: an enum value without a name");
        },
        [member, names](const nlohmann::json& v, T& t, const std::string& what,
                        const std::string& path) {
          std::vector<std::string> valid;
          for (const auto& n : names) valid.push_back(n.second);
          t.*member = names[detail::jsonChoice(v, valid, detail::jsonWhere(what, path))].first;
        });
  }
  template <class S>
  JsonFields& addObject(std::string key, S T::*member, const JsonFields<S>& fields) {
    return addCustom(
        std::move(key),
        [member, fields](const T& t, nlohmann::json& v) { fields.write(t.*member, v); },
        [member, fields](const nlohmann::json& v, T& t, const std::string& what,
                         const std::string& path) { fields.read(v, t.*member, what, path); });
  }

  std::vector<std::string> keys() const {
    std::vector<std::string> out;
    for (const auto& f : fields_) out.push_back(f.key);
    return out;
  }
  void write(const T& object, nlohmann::json& out) const {
    detail::jsonMakeObject(out);
    for (const auto& f : fields_) {
      if (f.write) f.write(object, detail::jsonSlot(out, f.key));
    }
  }
  // `path` names the object within the file (empty: the top level).
  void read(const nlohmann::json& in, T& object, const std::string& what,
            const std::string& path = {}) const {
    detail::jsonRequireObject(in, what, path);
    rejectUnknownKeys(in, keys(), what, path);
    for (const auto& f : fields_) {
      if (const nlohmann::json* v = detail::jsonFind(in, f.key))
        f.read(*v, object, what, path.empty() ? f.key : path + "." + f.key);
    }
  }

 private:
  struct Field {
    std::string key;
    Write write;
    Read read;
  };
  std::vector<Field> fields_;
};

// Options from JSON: the defaults, changed by the keys present (JsonFields::read), then
// requireValid(options.Check(), what).
template <class T>
T readOptionsJson(const JsonFields<T>& fields, const nlohmann::json& json,
                  const std::string& what) {
  T options;
  withJsonErrors(what, [&] { fields.read(json, options, what); });
  requireValid(options.Check(), what);
  return options;
}

}  // namespace hmr
