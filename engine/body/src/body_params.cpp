#include "hmr/body/body_params.h"

#include <fmt/format.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <vector>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

void flatten(const nlohmann::json& j, std::vector<double>& out, const std::string& where) {
  if (j.is_array()) {
    for (const auto& e : j) flatten(e, out, where);
  } else if (j.is_number()) {
    const double v = j.get<double>();
    if (!std::isfinite(v)) throw InputError(where + " holds a non-finite value");
    out.push_back(v);
  } else {
    throw InputError(fmt::format("{} must hold numbers, found {}", where, j.type_name()));
  }
}

std::vector<double> readKey(const nlohmann::json& json, const char* key, const std::string& what,
                            std::size_t expected, bool required) {
  std::vector<double> values;
  const std::string where = fmt::format("{}: key '{}'", what, key);
  if (!json.contains(key)) {
    if (required) throw InputError(where + " is missing");
    return values;
  }
  flatten(json.at(key), values, where);
  if (expected > 0 && values.size() != expected) {
    throw InputError(fmt::format("{} has {} values, expected {}", where, values.size(), expected));
  }
  return values;
}

}  // namespace

BodyParams bodyParamsFromJson(const nlohmann::json& json, const std::string& what) {
  if (!json.is_object()) throw InputError(what + ": expected a JSON object with body parameters");
  BodyParams p;
  // SMPL-style files (LiDARHuman26M, SLOPER4D) use "pose" (72), "trans" and "beta".
  auto orient = readKey(json, "global_orient", what, 3, false);
  auto body = readKey(json, "body_pose", what, 0, false);
  if (!body.empty() && body.size() != 63 && body.size() != 69) {
    throw InputError(
        fmt::format("{}: key 'body_pose' has {} values, expected 69 (SMPL) or 63 (SMPL-X body)",
                    what, body.size()));
  }
  if (orient.empty() && body.empty() && json.contains("pose")) {
    body = readKey(json, "pose", what, 72, false);
    orient.assign(body.begin(), body.begin() + 3);
    body.erase(body.begin(), body.begin() + 3);
  }
  const auto transl = readKey(json, json.contains("transl") ? "transl" : "trans", what, 3, false);
  const auto betas = readKey(json, json.contains("betas") ? "betas" : "beta", what, 0, false);
  for (std::size_t i = 0; i < orient.size(); ++i)
    p.pose(0, static_cast<Eigen::Index>(i)) = orient[i];
  for (std::size_t i = 0; i < body.size(); ++i) {
    p.pose(static_cast<Eigen::Index>(1 + i / 3), static_cast<Eigen::Index>(i % 3)) = body[i];
  }
  for (std::size_t i = 0; i < transl.size(); ++i)
    p.transl[static_cast<Eigen::Index>(i)] = transl[i];
  if (!betas.empty()) {
    p.betas =
        Eigen::Map<const Eigen::VectorXd>(betas.data(), static_cast<Eigen::Index>(betas.size()));
  }
  if (orient.empty() && body.empty() && transl.empty() && betas.empty()) {
    throw InputError(what +
                     ": none of the keys global_orient, body_pose, betas, transl is present");
  }
  return p;
}

BodyParams readBodyParams(const std::filesystem::path& path) {
  return bodyParamsFromJson(readJsonFile(path), path.string());
}

nlohmann::json bodyParamsToJson(const BodyParams& params) {
  std::vector<double> body(69);
  for (int i = 0; i < 69; ++i) body[static_cast<std::size_t>(i)] = params.pose(1 + i / 3, i % 3);
  nlohmann::json j;
  j["global_orient"] = {params.pose(0, 0), params.pose(0, 1), params.pose(0, 2)};
  j["body_pose"] = body;
  j["betas"] = std::vector<double>(params.betas.data(), params.betas.data() + params.betas.size());
  j["transl"] = {params.transl.x(), params.transl.y(), params.transl.z()};
  return j;
}

}  // namespace hmr
