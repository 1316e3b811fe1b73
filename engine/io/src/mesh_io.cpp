#include "hmr/io/mesh_io.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <span>
#include <sstream>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/io/ply.h"

namespace hmr {
namespace {

std::string lowerExtension(const std::filesystem::path& path) {
  std::string ext = path.extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return ext;
}

std::string readWholeFile(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open for reading", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void checkFaces(const Points3& vertices, const Faces3& faces) {
  if (faces.size() > 0 && (faces.minCoeff() < 0 || faces.maxCoeff() >= vertices.rows())) {
    throw InputError("mesh has a face index outside its vertex range");
  }
}

std::string objText(const Points3& v, const Faces3& f) {
  std::string out = "# written by LiDAR-HMR Studio\n";
  out.reserve(static_cast<std::size_t>(v.rows() * 40 + f.rows() * 24));
  for (Eigen::Index i = 0; i < v.rows(); ++i) {
    out += fmt::format("v {:.6f} {:.6f} {:.6f}\n", v(i, 0), v(i, 1), v(i, 2));
  }
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    out += fmt::format("f {} {} {}\n", f(i, 0) + 1, f(i, 1) + 1, f(i, 2) + 1);
  }
  return out;
}

std::string plyBytes(const Points3& v, const Faces3& f) {
  std::string out = fmt::format(
      "ply\nformat binary_little_endian 1.0\ncomment written by LiDAR-HMR Studio\n"
      "element vertex {}\nproperty float x\nproperty float y\nproperty float z\n"
      "element face {}\nproperty list uchar int vertex_indices\nend_header\n",
      v.rows(), f.rows());
  for (Eigen::Index i = 0; i < v.rows(); ++i) {
    for (int k = 0; k < 3; ++k) {
      const auto x = static_cast<float>(v(i, k));
      out.append(reinterpret_cast<const char*>(&x), 4);
    }
  }
  for (Eigen::Index i = 0; i < f.rows(); ++i) {
    out.push_back('\x03');
    for (int k = 0; k < 3; ++k) {
      const std::int32_t idx = f(i, k);
      out.append(reinterpret_cast<const char*>(&idx), 4);
    }
  }
  return out;
}

bool parseDouble(std::string_view token, double& value) {
  const auto [ptr, ec] = std::from_chars(token.data(), token.data() + token.size(), value);
  return ec == std::errc() && ptr == token.data() + token.size() && std::isfinite(value);
}

std::vector<std::string_view> splitWhitespace(std::string_view line) {
  std::vector<std::string_view> tokens;
  std::size_t i = 0;
  while (i < line.size()) {
    while (i < line.size() && (line[i] == ' ' || line[i] == '\t' || line[i] == '\r')) ++i;
    const std::size_t start = i;
    while (i < line.size() && line[i] != ' ' && line[i] != '\t' && line[i] != '\r') ++i;
    if (i > start) tokens.push_back(line.substr(start, i - start));
  }
  return tokens;
}

TriangleMesh readPly(const std::filesystem::path& path) {
  const std::string data = readWholeFile(path);
  const std::string file = path.string();
  const std::span<const std::uint8_t> bytes(reinterpret_cast<const std::uint8_t*>(data.data()),
                                            data.size());
  const PlyHeader header = parsePlyHeader(bytes, file);
  const PlyElement* vertex = header.find("vertex");
  if (vertex == nullptr || vertex->find("x") < 0 || vertex->find("y") < 0 ||
      vertex->find("z") < 0) {
    throw InputError(fmt::format("{}: PLY has no vertex element with x, y, z", file));
  }
  const int ix = vertex->find("x"), iy = vertex->find("y"), iz = vertex->find("z");
  TriangleMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(vertex->count), 3);
  std::vector<int> faces;
  readPlyData(
      bytes, file, header,
      {{"vertex",
        [&](std::uint64_t i, const double* s, const std::vector<std::int64_t>&) {
          mesh.vertices.row(static_cast<Eigen::Index>(i)) << s[ix], s[iy], s[iz];
        }},
       {"face", [&](std::uint64_t i, const double*, const std::vector<std::int64_t>& idx) {
          if (idx.size() < 3)
            throw InputError(fmt::format("{}: face {} has {} vertices", file, i, idx.size()));
          for (std::size_t k = 0; k < idx.size(); ++k) {
            if (idx[k] < 0 || idx[k] > std::numeric_limits<int>::max())
              throw InputError(fmt::format("{}: face {} has vertex index {}", file, i, idx[k]));
          }
          for (std::size_t k = 1; k + 1 < idx.size(); ++k)
            faces.insert(faces.end(), {static_cast<int>(idx[0]), static_cast<int>(idx[k]),
                                       static_cast<int>(idx[k + 1])});
        }}});
  mesh.faces = Eigen::Map<Faces3>(faces.data(), static_cast<Eigen::Index>(faces.size() / 3), 3);
  try {
    checkFaces(mesh.vertices, mesh.faces);
  } catch (const InputError& e) {
    throw InputError(file + ": " + e.what());
  }
  return mesh;
}

}  // namespace

void writeMesh(const std::filesystem::path& path, const Points3& vertices, const Faces3& faces) {
  checkFaces(vertices, faces);
  const std::string ext = lowerExtension(path);
  if (ext == ".obj") {
    writeFileAtomically(path, objText(vertices, faces));
  } else if (ext == ".ply") {
    writeFileAtomically(path, plyBytes(vertices, faces));
  } else {
    throw InputError(
        fmt::format("{}: unknown mesh format '{}' (use .obj or .ply)", path.string(), ext));
  }
}

ObjFile readObj(const std::filesystem::path& path) {
  const std::string data = readWholeFile(path);
  const std::string file = path.string();
  ObjFile obj;
  int group = -1;
  std::size_t line_no = 0, pos = 0;
  while (pos < data.size()) {
    std::size_t eol = data.find('\n', pos);
    if (eol == std::string::npos) eol = data.size();
    const std::string_view line(data.data() + pos, eol - pos);
    pos = eol + 1;
    ++line_no;
    const auto tokens = splitWhitespace(line);
    if (tokens.empty() || tokens[0][0] == '#') continue;
    if (tokens[0] == "v") {
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k) {
        if (tokens.size() < 4 || !parseDouble(tokens[static_cast<std::size_t>(k) + 1], p[k])) {
          throw InputError(fmt::format("{}:{}: bad vertex '{}'", file, line_no, line));
        }
      }
      obj.positions.push_back(p);
    } else if (tokens[0] == "f") {
      std::vector<int> polygon;
      for (std::size_t t = 1; t < tokens.size(); ++t) {
        const std::string_view ref = tokens[t].substr(0, tokens[t].find('/'));
        long idx = 0;
        const auto [ptr, ec] = std::from_chars(ref.data(), ref.data() + ref.size(), idx);
        const long n = static_cast<long>(obj.positions.size());
        if (ec != std::errc() || ptr != ref.data() + ref.size() || idx == 0 || idx > n ||
            idx < -n) {
          throw InputError(fmt::format("{}:{}: bad vertex reference '{}' ({} vertices so far)",
                                       file, line_no, tokens[t], n));
        }
        polygon.push_back(static_cast<int>(idx > 0 ? idx - 1 : n + idx));
      }
      if (polygon.size() < 3)
        throw InputError(fmt::format("{}:{}: face with fewer than 3 vertices", file, line_no));
      obj.polygons.push_back(std::move(polygon));
      obj.polygon_group.push_back(group);
    } else if (tokens[0] == "g") {
      const std::string name = tokens.size() > 1 ? std::string(tokens[1]) : std::string();
      group = -1;
      for (std::size_t g = 0; g < obj.group_names.size(); ++g) {
        if (obj.group_names[g] == name) group = static_cast<int>(g);
      }
      if (group < 0) {
        obj.group_names.push_back(name);
        group = static_cast<int>(obj.group_names.size()) - 1;
      }
    }
  }
  return obj;
}

TriangleMesh readMesh(const std::filesystem::path& path) {
  const std::string ext = lowerExtension(path);
  if (ext == ".ply") {
    TriangleMesh mesh = readPly(path);
    if (mesh.vertices.rows() == 0) throw InputError(path.string() + ": the file has no vertices");
    return mesh;
  }
  if (ext != ".obj") {
    throw InputError(
        fmt::format("{}: unknown mesh format '{}' (use .obj or .ply)", path.string(), ext));
  }
  const ObjFile obj = readObj(path);
  TriangleMesh mesh;
  mesh.vertices.resize(static_cast<Eigen::Index>(obj.positions.size()), 3);
  for (std::size_t i = 0; i < obj.positions.size(); ++i) {
    mesh.vertices.row(static_cast<Eigen::Index>(i)) = obj.positions[i].transpose();
  }
  std::vector<int> faces;
  for (const auto& p : obj.polygons) {
    for (std::size_t k = 1; k + 1 < p.size(); ++k)
      faces.insert(faces.end(), {p[0], p[k], p[k + 1]});
  }
  mesh.faces = Eigen::Map<Faces3>(faces.data(), static_cast<Eigen::Index>(faces.size() / 3), 3);
  if (mesh.vertices.rows() == 0) throw InputError(path.string() + ": the file has no vertices");
  try {
    checkFaces(mesh.vertices, mesh.faces);
  } catch (const InputError& e) {
    throw InputError(path.string() + ": " + e.what());
  }
  return mesh;
}

}  // namespace hmr
