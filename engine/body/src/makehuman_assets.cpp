#include "makehuman_assets.h"

#include <fmt/format.h>
#include <zlib.h>

#include <charconv>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"

namespace hmr::detail {
namespace {

std::filesystem::path requireFile(const std::filesystem::path& root, const std::string& relative) {
  const std::filesystem::path p = root / relative;
  std::error_code ec;
  if (!std::filesystem::is_regular_file(p, ec)) {
    throw InputError(fmt::format(
        "MakeHuman assets at '{}' are incomplete: '{}' is missing (expected the asset set "
        "described "
        "in shared/makehuman/README.md; give the folder as the option assets_dir or "
        "configure with -DHMR_MAKEHUMAN_DIR)",
        root.string(), relative));
  }
  return p;
}

std::vector<int> readMirror(const std::filesystem::path& path, std::size_t count) {
  std::ifstream in(path);
  std::vector<int> mirror(count, -1);
  std::size_t line_no = 0;
  std::string line;
  while (std::getline(in, line)) {
    ++line_no;
    long a = -1, b = -1;
    char side = 0;
    if (std::sscanf(line.c_str(), "%ld %ld %c", &a, &b, &side) < 2 || a < 0 || b < 0 ||
        static_cast<std::size_t>(a) >= count || static_cast<std::size_t>(b) >= count) {
      throw InputError(fmt::format("{}:{}: bad mirror line '{}'", path.string(), line_no, line));
    }
    mirror[static_cast<std::size_t>(a)] = static_cast<int>(b);
  }
  for (std::size_t i = 0; i < count; ++i) {
    if (mirror[i] < 0)
      throw InputError(fmt::format("{}: vertex {} has no mirror entry", path.string(), i));
  }
  return mirror;
}

}  // namespace

MakeHumanAssets loadMakeHumanAssets(const std::filesystem::path& root) {
  std::error_code ec;
  if (!std::filesystem::is_directory(root, ec)) {
    throw InputError(fmt::format(
        "MakeHuman asset folder '{}' does not exist (the default body model is built from the CC0 "
        "assets in shared/makehuman; give their folder as the option assets_dir or "
        "configure with -DHMR_MAKEHUMAN_DIR=DIR)",
        root.string()));
  }
  MakeHumanAssets a;
  a.root = root;
  const ObjFile obj = readObj(requireFile(root, "3dobjs/base.obj"));
  a.base.resize(static_cast<Eigen::Index>(obj.positions.size()), 3);
  for (std::size_t i = 0; i < obj.positions.size(); ++i)
    a.base.row(static_cast<Eigen::Index>(i)) = obj.positions[i].transpose();
  std::map<std::string, std::set<int>> group_vertices;
  int body_group = -1;
  for (std::size_t g = 0; g < obj.group_names.size(); ++g) {
    if (obj.group_names[g] == "body") body_group = static_cast<int>(g);
  }
  if (body_group < 0)
    throw InputError(fmt::format("{}: no 'body' group", (root / "3dobjs/base.obj").string()));
  for (std::size_t f = 0; f < obj.polygons.size(); ++f) {
    const int g = obj.polygon_group[f];
    if (g < 0) continue;
    const auto& poly = obj.polygons[f];
    group_vertices[obj.group_names[static_cast<std::size_t>(g)]].insert(poly.begin(), poly.end());
    if (g != body_group) continue;
    if (poly.size() != 4) {
      throw InputError(fmt::format("{}: body polygon {} has {} vertices, expected a quad",
                                   (root / "3dobjs/base.obj").string(), f, poly.size()));
    }
    a.body_quads.push_back({poly[0], poly[1], poly[2], poly[3]});
    for (const int v : poly) a.body_vertices = std::max(a.body_vertices, v + 1);
  }
  if (static_cast<std::size_t>(a.body_vertices) != group_vertices["body"].size()) {
    throw InputError(fmt::format("{}: the body group does not use vertices 0..{} contiguously",
                                 (root / "3dobjs/base.obj").string(), a.body_vertices - 1));
  }
  a.mirror = readMirror(requireFile(root, "mesh_metadata/hm08.mirror"), obj.positions.size());

  const std::filesystem::path rig_path = requireFile(root, "rigs/standard/rig.game_engine.json");
  const nlohmann::json rig = readJsonFile(rig_path);
  withJsonErrors(rig_path.string(), [&] {
    for (const auto& [name, bone] : rig.items()) {
      MakeHumanBone b;
      b.name = name;
      b.parent = bone.at("parent").get<std::string>();
      const auto& head = bone.at("head");
      const std::string strategy = head.at("strategy").get<std::string>();
      if (strategy == "CUBE") {
        const std::string cube = head.at("cube_name").get<std::string>();
        const auto it = group_vertices.find(cube);
        if (it == group_vertices.end()) {
          throw InputError(fmt::format("{}: bone '{}' uses cube '{}', which base.obj lacks",
                                       rig_path.string(), name, cube));
        }
        b.head_vertices.assign(it->second.begin(), it->second.end());
      } else if (strategy == "MEAN" || strategy == "VERTEX") {
        for (const auto& v : head.at("vertex_indices"))
          b.head_vertices.push_back(jsonInt(v, rig_path.string() + ": bone " + name));
      } else {
        throw InputError(fmt::format("{}: bone '{}' has unknown head strategy '{}'",
                                     rig_path.string(), name, strategy));
      }
      for (const int v : b.head_vertices) {
        if (v < 0 || v >= a.base.rows())
          throw InputError(
              fmt::format("{}: bone '{}' references vertex {}", rig_path.string(), name, v));
      }
      a.bones.push_back(std::move(b));
    }
  });

  const std::filesystem::path weights_path =
      requireFile(root, "rigs/standard/weights.game_engine.json");
  const nlohmann::json weights = readJsonFile(weights_path);
  withJsonErrors(weights_path.string(), [&] {
    for (const auto& [bone, list] : weights.at("weights").items()) {
      auto& out = a.bone_weights[bone];
      for (const auto& e : list) {
        const int v = jsonInt(e.at(0), weights_path.string() + ": vertex index");
        const double w = e.at(1).get<double>();
        if (v < 0 || v >= a.base.rows() || !(w >= 0)) {
          throw InputError(fmt::format("{}: bone '{}' has a bad entry [{}, {}]",
                                       weights_path.string(), bone, v, w));
        }
        out.emplace_back(v, w);
      }
    }
  });
  return a;
}

ShapeTarget readShapeTarget(const std::filesystem::path& path) {
  gzFile gz = gzopen(path.c_str(), "rb");
  if (gz == nullptr) throw InputError(fmt::format("{}: cannot open shape target", path.string()));
  std::string text;
  char buffer[1 << 16];
  int n = 0;
  while ((n = gzread(gz, buffer, sizeof(buffer))) > 0)
    text.append(buffer, static_cast<std::size_t>(n));
  const bool failed = n < 0;
  gzclose(gz);
  if (failed) throw InputError(fmt::format("{}: corrupt gzip data", path.string()));
  ShapeTarget t;
  std::size_t pos = 0, line_no = 0;
  while (pos < text.size()) {
    std::size_t eol = text.find('\n', pos);
    if (eol == std::string::npos) eol = text.size();
    ++line_no;
    const char* p = text.data() + pos;
    const char* end = text.data() + eol;
    pos = eol + 1;
    while (p < end && (*p == ' ' || *p == '\r')) ++p;
    if (p == end || *p == '#') continue;
    int v = 0;
    double d[3];
    auto r = std::from_chars(p, end, v);
    bool ok = r.ec == std::errc();
    p = r.ptr;
    for (double& x : d) {
      while (ok && p < end && *p == ' ') ++p;
      const auto rr = std::from_chars(p, end, x);
      ok = ok && rr.ec == std::errc();
      p = rr.ptr;
    }
    if (!ok || v < 0)
      throw InputError(fmt::format("{}:{}: bad target line", path.string(), line_no));
    t.vertex.push_back(v);
    t.offset.emplace_back(d[0], d[1], d[2]);
  }
  return t;
}

}  // namespace hmr::detail
