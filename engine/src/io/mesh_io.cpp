#include "hmr/io/mesh_io.h"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"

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
  const std::size_t end = data.find("end_header\n");
  if (data.rfind("ply", 0) != 0 || end == std::string::npos) {
    throw InputError(fmt::format("{}: not a PLY file (no 'ply' magic or 'end_header')", file));
  }
  std::istringstream header(data.substr(0, end));
  std::string line, format;
  std::size_t vertex_count = 0, face_count = 0;
  std::vector<std::string> vertex_props;
  std::string current;
  while (std::getline(header, line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      ls >> format;
    } else if (word == "element") {
      ls >> current;
      std::size_t n = 0;
      ls >> n;
      if (current == "vertex") vertex_count = n;
      if (current == "face") face_count = n;
    } else if (word == "property" && current == "vertex") {
      std::string type, name;
      ls >> type >> name;
      if (type != "float" && type != "float32") {
        throw InputError(
            fmt::format("{}: vertex property '{}' of type '{}' is not supported (float only)", file,
                        name, type));
      }
      vertex_props.push_back(name);
    }
  }
  if (vertex_props.size() < 3 || vertex_props[0] != "x" || vertex_props[1] != "y" ||
      vertex_props[2] != "z") {
    throw InputError(fmt::format("{}: vertex properties must start with float x, y, z", file));
  }
  TriangleMesh mesh;
  std::size_t offset = end + std::strlen("end_header\n");
  const std::size_t stride = vertex_props.size() * 4;
  if (format == "binary_little_endian") {
    if (vertex_count > (data.size() - offset) / stride) {
      throw InputError(fmt::format("{}: header declares {} vertices but the file ends at byte {}",
                                   file, vertex_count, data.size()));
    }
    mesh.vertices.resize(static_cast<Eigen::Index>(vertex_count), 3);
    for (std::size_t i = 0; i < vertex_count; ++i, offset += stride) {
      for (int k = 0; k < 3; ++k) {
        float x;
        std::memcpy(&x, data.data() + offset + 4 * static_cast<std::size_t>(k), 4);
        mesh.vertices(static_cast<Eigen::Index>(i), k) = x;
      }
    }
    std::vector<int> faces;
    for (std::size_t i = 0; i < face_count; ++i) {
      if (offset + 1 > data.size()) {
        throw InputError(
            fmt::format("{}: truncated at byte {} (face {} of {})", file, offset, i, face_count));
      }
      const auto n = static_cast<unsigned char>(data[offset++]);
      if (n < 3 || offset + 4u * n > data.size()) {
        throw InputError(
            fmt::format("{}: bad or truncated face {} at byte {}", file, i, offset - 1));
      }
      std::vector<std::int32_t> idx(n);
      std::memcpy(idx.data(), data.data() + offset, 4u * n);
      offset += 4u * n;
      for (unsigned k = 1; k + 1 < n; ++k) faces.insert(faces.end(), {idx[0], idx[k], idx[k + 1]});
    }
    mesh.faces = Eigen::Map<Faces3>(faces.data(), static_cast<Eigen::Index>(faces.size() / 3), 3);
  } else if (format == "ascii") {
    std::istringstream body(data.substr(offset));
    mesh.vertices.resize(static_cast<Eigen::Index>(vertex_count), 3);
    std::vector<int> faces;
    for (std::size_t i = 0; i < vertex_count; ++i) {
      if (!std::getline(body, line))
        throw InputError(fmt::format("{}: ends at vertex {} of {}", file, i, vertex_count));
      const auto tokens = splitWhitespace(line);
      for (int k = 0; k < 3; ++k) {
        double x = 0;
        if (tokens.size() < 3 || !parseDouble(tokens[static_cast<std::size_t>(k)], x)) {
          throw InputError(fmt::format("{}: bad vertex {}: '{}'", file, i, line));
        }
        mesh.vertices(static_cast<Eigen::Index>(i), k) = x;
      }
    }
    for (std::size_t i = 0; i < face_count; ++i) {
      std::vector<int> idx;
      if (!std::getline(body, line))
        throw InputError(fmt::format("{}: ends at face {} of {}", file, i, face_count));
      std::istringstream ls(line);
      int n = 0;
      ls >> n;
      idx.resize(static_cast<std::size_t>(std::max(n, 0)));
      for (int& x : idx) ls >> x;
      if (n < 3 || !ls) throw InputError(fmt::format("{}: bad face {}: '{}'", file, i, line));
      for (std::size_t k = 1; k + 1 < idx.size(); ++k)
        faces.insert(faces.end(), {idx[0], idx[k], idx[k + 1]});
    }
    mesh.faces = Eigen::Map<Faces3>(faces.data(), static_cast<Eigen::Index>(faces.size() / 3), 3);
  } else {
    throw InputError(fmt::format(
        "{}: PLY format '{}' is not supported (ascii, binary_little_endian)", file, format));
  }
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
  if (ext == ".ply") return readPly(path);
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
  return mesh;
}

}  // namespace hmr
