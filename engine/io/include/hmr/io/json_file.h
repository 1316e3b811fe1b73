#pragma once
// JSON files and checked values. readJsonFile throws hmr::InputError naming the file and the
// byte offset of a syntax error, and refuses nesting deeper than kMaxJsonDepth (recursive
// readers, and nlohmann's own copy and dump, would otherwise overflow the stack);
// writeJsonFile writes atomically (hmr::IoError on failure).
//
// The integer readers check the range: get<int>() on a JSON number such as 1e300 is undefined
// behaviour. `where` names the value in the message ("file: person 3: key 'id'").
#include <cstddef>
#include <filesystem>
#include <functional>
#include <nlohmann/json_fwd.hpp>
#include <string>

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

}  // namespace hmr
