#pragma once
// JSON files. readJsonFile throws hmr::InputError naming the file and the byte offset of a
// syntax error; writeJsonFile writes atomically (hmr::IoError on failure).
#include <filesystem>
#include <nlohmann/json_fwd.hpp>

namespace hmr {

nlohmann::json readJsonFile(const std::filesystem::path& path);
void writeJsonFile(const std::filesystem::path& path, const nlohmann::json& value);

}  // namespace hmr
