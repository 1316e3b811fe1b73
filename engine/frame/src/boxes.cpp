#include "hmr/frame/boxes.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

bool endsWith(const std::string& s, const std::string& end) {
  return s.size() > end.size() && s.compare(s.size() - end.size(), end.size(), end) == 0;
}

Eigen::Vector3d finite3(const Eigen::Vector3d& v, const std::string& where, const char* key) {
  if (!v.allFinite()) throw InputError(fmt::format("{}: key '{}' is not finite", where, key));
  return v;
}

}  // namespace

std::filesystem::path boxesJsonBeside(const std::filesystem::path& cloud) {
  std::string name = cloud.filename().string();
  for (const char* ext : {".pcd.bin", ".bin", ".pcd"}) {
    if (endsWith(name, ext)) {
      name.resize(name.size() - std::string(ext).size());
      break;
    }
  }
  return cloud.parent_path() / (name + ".boxes.json");
}

std::vector<PersonAnnotation> readBoxesJson(const std::filesystem::path& path) {
  const nlohmann::json j = readJsonFile(path);
  const std::string what = path.string();
  std::vector<PersonAnnotation> out;
  withJsonErrors(what, [&] {
    const nlohmann::json& objects = j.at("objects");
    if (!objects.is_array()) throw InputError(what + ": key 'objects' is not an array");
    for (std::size_t i = 0; i < objects.size(); ++i) {
      const nlohmann::json& o = objects[i];
      const std::string where = fmt::format("{}: objects[{}]", what, i);
      withJsonErrors(where, [&] {
        const std::string category = o.at("category").get<std::string>();
        if (category != "pedestrian" && category.rfind("human.pedestrian", 0) != 0) return;
        const auto vec3 = [&](const char* key) {
          const nlohmann::json& v = o.at(key);
          if (!v.is_array() || v.size() != 3)
            throw InputError(fmt::format("{}: key '{}' needs 3 numbers", where, key));
          return finite3({v[0].get<double>(), v[1].get<double>(), v[2].get<double>()}, where, key);
        };
        Box3 box;
        box.center = vec3("center");
        box.size = vec3("size_lwh");
        if (!(box.size.array() > 0).all())
          throw InputError(fmt::format("{}: key 'size_lwh' must be positive", where));
        box.yaw = o.value("yaw", 0.0);
        PersonAnnotation a;
        a.id = static_cast<int>(out.size()) + 1;
        a.box = box;
        a.num_points = jsonInt(o, "num_lidar_pts", -1, where);
        out.push_back(a);
      });
    }
  });
  return out;
}

std::filesystem::path sustechLabelFor(const std::filesystem::path& cloud) {
  if (cloud.parent_path().filename() != "lidar") return {};
  return cloud.parent_path().parent_path() / "label" / (cloud.stem().string() + ".json");
}

std::vector<PersonAnnotation> readSustechLabels(const std::filesystem::path& path) {
  const nlohmann::json j = readJsonFile(path);
  const std::string what = path.string();
  if (!j.is_array())
    throw InputError(what + ": a SUSTechPOINTS label file is a JSON array of objects");
  std::vector<PersonAnnotation> out;
  withJsonErrors(what, [&] {
    for (std::size_t i = 0; i < j.size(); ++i) {
      const nlohmann::json& o = j[i];
      const std::string where = fmt::format("{}: [{}]", what, i);
      if (!o.is_object()) throw InputError(where + ": not an object");
      withJsonErrors(where, [&] {
        const std::string type = o.at("obj_type").get<std::string>();
        if (type != "Pedestrian" && type != "Rider") return;
        const nlohmann::json& psr = o.at("psr");
        const auto xyz = [&](const char* key) {
          const nlohmann::json& v = psr.at(key);
          return finite3(
              {v.at("x").get<double>(), v.at("y").get<double>(), v.at("z").get<double>()}, where,
              key);
        };
        Box3 box;
        box.center = xyz("position");
        box.size = xyz("scale");
        if (!(box.size.array() > 0).all())
          throw InputError(fmt::format("{}: key 'psr.scale' must be positive", where));
        box.yaw = xyz("rotation").z();
        PersonAnnotation a;
        a.id = static_cast<int>(out.size()) + 1;
        if (o.contains("obj_id") && o["obj_id"].is_string()) {
          const std::string id = o["obj_id"].get<std::string>();
          int v = 0;
          const auto r = std::from_chars(id.data(), id.data() + id.size(), v);
          const bool taken = std::any_of(out.begin(), out.end(),
                                         [&](const PersonAnnotation& p) { return p.id == v; });
          if (r.ec == std::errc() && r.ptr == id.data() + id.size() && v > 0 && !taken) a.id = v;
        }
        a.box = box;
        out.push_back(a);
      });
    }
  });
  return out;
}

void countPointsInBoxes(const PointCloud& cloud, std::vector<PersonAnnotation>& persons) {
  for (PersonAnnotation& a : persons) {
    if (a.num_points >= 0 || !a.box) continue;
    a.num_points = 0;
    for (const Eigen::Vector3f& p : cloud.points)
      a.num_points += a.box->contains(cloud.origin + p.cast<double>()) ? 1 : 0;
  }
}

}  // namespace hmr
