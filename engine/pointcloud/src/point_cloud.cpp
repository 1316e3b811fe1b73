#include "hmr/io/point_cloud.h"

#include <fmt/format.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/lzf.h>
#include <pcl/io/pcd_io.h>

#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <vector>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/io/mapped_file.h"

namespace hmr {
namespace {

void addField(pcl::PCLPointCloud2& c, const char* name, std::uint8_t type, std::uint32_t& offset) {
  pcl::PCLPointField f;
  f.name = name;
  f.offset = offset;
  f.datatype = type;
  f.count = 1;
  c.fields.push_back(f);
  offset += 4;
}

// ---- Reading: the header is parsed and checked against the file here (PCL trusts headers and
// crashed on malformed ones while fuzzing), the data decoded here; PCL's LZF decompressor
// unpacks binary_compressed data. ----

struct PcdHeader {
  std::vector<std::string> fields;
  std::vector<std::size_t> sizes, counts;
  std::vector<std::string> types;
  std::uint64_t width = 0, height = 0, points = 0;
  std::string data;
  std::size_t data_offset = 0;  // first byte after the DATA line
  // The VIEWPOINT translation when its rotation is the identity, else zero.
  Eigen::Vector3d viewpoint = Eigen::Vector3d::Zero();
  std::size_t pointStep() const {
    std::size_t s = 0;
    for (std::size_t i = 0; i < sizes.size(); ++i) s += sizes[i] * counts[i];
    return s;
  }
};

std::uint64_t parseCount(const std::string& file, const std::string& key, std::istringstream& in,
                         std::size_t offset) {
  std::string token;
  in >> token;
  try {
    std::size_t used = 0;
    const long long v = std::stoll(token, &used);
    if (used == token.size() && v >= 0) return static_cast<std::uint64_t>(v);
  } catch (const std::exception&) {
  }
  throw InputError(fmt::format("{}: PCD header field {} at offset {} is not a count: '{}'", file,
                               key, offset, token));
}

// VIEWPOINT tx ty tz qw qx qy qz: the translation when the rotation is the identity (the points
// are then relative to it), else zero (a rotated viewpoint does not move the points).
Eigen::Vector3d parseViewpoint(const std::string& file, std::istringstream& in,
                               std::size_t offset) {
  double v[7];
  for (double& x : v) {
    std::string token;
    in >> token;
    const auto r = std::from_chars(token.data(), token.data() + token.size(), x);
    if (token.empty() || r.ec != std::errc() || r.ptr != token.data() + token.size() ||
        !std::isfinite(x))
      throw InputError(fmt::format(
          "{}: PCD VIEWPOINT at offset {} is not 7 finite numbers (tx ty tz qw qx qy qz)", file,
          offset));
  }
  if (v[3] != 1 || v[4] != 0 || v[5] != 0 || v[6] != 0) return Eigen::Vector3d::Zero();
  return {v[0], v[1], v[2]};
}

PcdHeader parseHeader(const MappedFile& m) {
  const std::string file = m.path().string();
  PcdHeader h;
  std::size_t pos = 0;
  bool have_points = false;
  const auto* bytes = reinterpret_cast<const char*>(m.data());
  while (pos < m.size() && h.data.empty()) {
    std::size_t end = pos;
    while (end < m.size() && bytes[end] != '\n') ++end;
    if (end - pos > 4096)
      throw InputError(fmt::format("{}: PCD header line at offset {} is too long", file, pos));
    std::string line(bytes + pos, end - pos);
    const std::size_t line_offset = pos;
    pos = end + 1;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string key;
    in >> key;
    if (key == "FIELDS") {
      for (std::string f; in >> f;) h.fields.push_back(f);
    } else if (key == "SIZE" || key == "COUNT") {
      auto& v = key == "SIZE" ? h.sizes : h.counts;
      for (std::string f; in >> f;) {
        std::istringstream one(f);
        v.push_back(static_cast<std::size_t>(parseCount(file, key, one, line_offset)));
      }
    } else if (key == "WIDTH") {
      h.width = parseCount(file, key, in, line_offset);
    } else if (key == "HEIGHT") {
      h.height = parseCount(file, key, in, line_offset);
    } else if (key == "POINTS") {
      h.points = parseCount(file, key, in, line_offset);
      have_points = true;
    } else if (key == "DATA") {
      in >> h.data;
      if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        throw InputError(
            fmt::format("{}: PCD DATA '{}' at offset {} is not ascii, binary or binary_compressed",
                        file, h.data, line_offset));
    } else if (key == "TYPE") {
      for (std::string t; in >> t;) h.types.push_back(t);
    } else if (key == "VIEWPOINT") {
      h.viewpoint = parseViewpoint(file, in, line_offset);
    } else if (key != "VERSION") {
      throw InputError(fmt::format("{}: unknown PCD header line at offset {}: '{}'", file,
                                   line_offset, line.substr(0, 60)));
    }
  }
  if (h.data.empty())
    throw InputError(file + ": PCD header has no DATA line (truncated or not a PCD file)");
  h.data_offset = std::min(pos, m.size());
  if (h.counts.empty()) h.counts.assign(h.fields.size(), 1);
  if (h.fields.empty() || h.sizes.size() != h.fields.size() || h.counts.size() != h.fields.size())
    throw InputError(fmt::format("{}: PCD header lists {} FIELDS, {} SIZE and {} COUNT entries",
                                 file, h.fields.size(), h.sizes.size(), h.counts.size()));
  if (h.types.empty()) h.types.assign(h.fields.size(), "F");
  if (h.types.size() != h.fields.size())
    throw InputError(fmt::format("{}: PCD header lists {} FIELDS but {} TYPE entries", file,
                                 h.fields.size(), h.types.size()));
  for (std::size_t k = 0; k < h.fields.size(); ++k) {
    const std::string& t = h.types[k];
    const std::size_t sz = h.sizes[k];
    const bool ok = (t == "F" && (sz == 4 || sz == 8)) ||
                    ((t == "U" || t == "I") && (sz == 1 || sz == 2 || sz == 4 || sz == 8));
    if (!ok)
      throw InputError(
          fmt::format("{}: PCD field '{}' has TYPE '{}' with SIZE {} (F 4/8, U or I 1/2/4/8)", file,
                      h.fields[k], t.substr(0, 8), sz));
    if (h.counts[k] > 4096)
      throw InputError(
          fmt::format("{}: PCD field '{}' has COUNT {} (0-4096)", file, h.fields[k], h.counts[k]));
    if (h.counts[k] == 0)  // as PCL: the field holds no bytes and is dropped (SUSTechPOINTS)
      logger().warn("{}: PCD field '{}' has COUNT 0 and is ignored, as PCL does", file,
                    h.fields[k]);
  }
  if (h.height == 0) h.height = 1;
  if (!have_points) h.points = h.width * h.height;
  if (h.points != h.width * h.height)
    throw InputError(fmt::format("{}: PCD header says POINTS {} but WIDTH x HEIGHT is {} x {}",
                                 file, h.points, h.width, h.height));
  return h;
}

void checkData(const MappedFile& m, const PcdHeader& h) {
  const std::string file = m.path().string();
  const std::uint64_t need = h.points * h.pointStep();
  if (h.data == "binary") {
    if (h.points > 0 && h.pointStep() > 0 && (m.size() - h.data_offset) / h.pointStep() < h.points)
      throw InputError(
          fmt::format("{}: PCD header says {} points ({} bytes from offset {}), but the file ends "
                      "after {} bytes of data",
                      file, h.points, need, h.data_offset, m.size() - h.data_offset));
  } else if (h.data == "binary_compressed") {
    const auto compressed = m.get<std::uint32_t>(h.data_offset, "PCD compressed size");
    const auto raw = m.get<std::uint32_t>(h.data_offset + 4, "PCD uncompressed size");
    if (raw != need)
      throw InputError(
          fmt::format("{}: PCD header says {} points ({} bytes) but the compressed block at offset "
                      "{} unpacks to {} bytes",
                      file, h.points, need, h.data_offset, raw));
    m.require(h.data_offset + 8, compressed, "the PCD compressed block");
  } else {
    std::uint64_t lines = 0;
    bool in_line = false;
    for (std::size_t i = h.data_offset; i < m.size(); ++i) {
      const char c = static_cast<char>(m.data()[i]);
      if (c == '\n') {
        lines += in_line ? 1 : 0;
        in_line = false;
      } else if (c != '\r' && c != ' ') {
        in_line = true;
      }
    }
    lines += in_line ? 1 : 0;
    if (lines < h.points)
      throw InputError(fmt::format(
          "{}: PCD header says {} points but the ascii data from offset {} has {} lines", file,
          h.points, h.data_offset, lines));
  }
}

// A value of type t (F, U, I) and size n at p, as double.
double valueAt(const std::uint8_t* p, char t, std::size_t n) {
  auto load = [p](auto v) {
    std::memcpy(&v, p, sizeof(v));
    return static_cast<double>(v);
  };
  if (t == 'F') return n == 4 ? load(float{}) : load(double{});
  if (t == 'U') {
    if (n == 1) return load(std::uint8_t{});
    if (n == 2) return load(std::uint16_t{});
    if (n == 4) return load(std::uint32_t{});
    return load(std::uint64_t{});
  }
  if (n == 1) return load(std::int8_t{});
  if (n == 2) return load(std::int16_t{});
  if (n == 4) return load(std::int32_t{});
  return load(std::int64_t{});
}

float toFloat(double v) {
  return std::abs(v) <= std::numeric_limits<float>::max() ? static_cast<float>(v)
                                                          : std::numeric_limits<float>::infinity();
}

}  // namespace

void writePcd(const std::filesystem::path& path, const PointCloud& cloud) {
  const bool has_label = !cloud.label.empty();
  if ((!cloud.intensity.empty() && cloud.intensity.size() != cloud.size()) ||
      (has_label && cloud.label.size() != cloud.size())) {
    throw InputError(
        fmt::format("{}: intensity/label counts differ from the point count", path.string()));
  }
  if (!cloud.origin.allFinite())
    throw InputError(fmt::format("{}: the cloud's origin is not finite", path.string()));
  pcl::PCLPointCloud2 c;
  std::uint32_t offset = 0;
  addField(c, "x", pcl::PCLPointField::FLOAT32, offset);
  addField(c, "y", pcl::PCLPointField::FLOAT32, offset);
  addField(c, "z", pcl::PCLPointField::FLOAT32, offset);
  addField(c, "intensity", pcl::PCLPointField::FLOAT32, offset);
  if (has_label) addField(c, "label", pcl::PCLPointField::UINT32, offset);
  c.point_step = offset;
  c.width = static_cast<std::uint32_t>(cloud.size());
  c.height = 1;
  c.row_step = c.point_step * c.width;
  c.is_dense = true;
  c.data.resize(static_cast<std::size_t>(c.row_step));
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    std::uint8_t* p = c.data.data() + i * c.point_step;
    const float v[4] = {cloud.points[i].x(), cloud.points[i].y(), cloud.points[i].z(),
                        cloud.intensity.empty() ? 0.0f : cloud.intensity[i]};
    std::memcpy(p, v, sizeof(v));
    if (has_label) std::memcpy(p + 16, &cloud.label[i], 4);
  }
  // PCL's header, with the origin as the VIEWPOINT translation: PCL would write it in float
  // (6 cm near 637 km), so it is written here with every digit a double needs.
  std::string header = pcl::PCDWriter().generateHeaderBinary(c, Eigen::Vector4f::Zero(),
                                                             Eigen::Quaternionf::Identity());
  const std::string identity = "VIEWPOINT 0 0 0 1 0 0 0";
  const std::size_t at = header.find(identity);
  check(at != std::string::npos, "writePcd: PCL's PCD header has no identity VIEWPOINT line");
  header.replace(at, identity.size(),
                 fmt::format("VIEWPOINT {} {} {} 1 0 0 0", cloud.origin.x(), cloud.origin.y(),
                             cloud.origin.z()));
  header += "DATA binary\n";
  writeFileAtomically(path, [&](const std::filesystem::path& temp) {
    std::ofstream out(temp, std::ios::binary);
    out.write(header.data(), static_cast<std::streamsize>(header.size()));
    out.write(reinterpret_cast<const char*>(c.data.data()),
              static_cast<std::streamsize>(c.data.size()));
    out.close();
    if (!out) throw IoError(fmt::format("{}: cannot write the PCD", temp.string()));
  });
}

std::optional<Eigen::Vector3d> automaticOrigin(const Eigen::Vector3d& p) {
  constexpr double kImplausible = 1e9;
  if (!(p.array().abs() <= kImplausible).all()) return std::nullopt;  // NaN fails too
  if ((p.array().abs() <= kAutomaticOriginAbove).all()) return Eigen::Vector3d::Zero();
  return Eigen::Vector3d(p.array().round().matrix());
}

void checkPointLimit(const std::filesystem::path& path, std::uint64_t count,
                     std::uint64_t max_points) {
  if (count > max_points) {
    throw InputError(
        fmt::format("{}: {} points exceed the limit of {} points a frame (memory bound; raise the "
                    "read option max_points or split the file)",
                    path.string(), count, max_points));
  }
}

PointCloud readPcd(const std::filesystem::path& path, std::uint64_t max_points) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(file + ": no such file");
  const MappedFile m(path);
  const PcdHeader h = parseHeader(m);
  checkPointLimit(path, h.points, max_points);
  checkData(m, h);
  // Where each wanted field's first value lies: byte offset in a point record, and column.
  struct Field {
    int index = -1;
    std::size_t offset = 0, column = 0;
  };
  auto find = [&](const char* name) {
    Field f;
    std::size_t offset = 0, column = 0;
    for (std::size_t k = 0; k < h.fields.size(); ++k) {
      if (h.fields[k] == name && h.counts[k] > 0) {
        f.index = static_cast<int>(k);
        f.offset = offset;
        f.column = column;
        return f;
      }
      offset += h.sizes[k] * h.counts[k];
      column += h.counts[k];
    }
    return f;
  };
  const Field fx = find("x"), fy = find("y"), fz = find("z"), fi = find("intensity"),
              fl = find("label");
  if (fx.index < 0 || fy.index < 0 || fz.index < 0)
    throw InputError(file + ": PCD lacks x, y or z fields");
  const auto n = static_cast<std::size_t>(h.points);
  PointCloud out;
  out.points.reserve(n);
  if (fi.index >= 0) out.intensity.reserve(n);
  if (fl.index >= 0) out.label.reserve(n);
  // Points are stored relative to the origin (see PointCloud): a VIEWPOINT origin's points are
  // relative in the file already; an automatic origin is subtracted here, in double.
  out.origin = h.viewpoint;
  std::optional<Eigen::Vector3d> origin;  // what is subtracted, once decided
  if (!h.viewpoint.isZero()) origin = Eigen::Vector3d::Zero();
  auto add = [&](double x, double y, double z, double intensity, double label) {
    if (!origin) {
      origin = automaticOrigin({x, y, z});
      if (origin) {
        out.origin = *origin;
        // Points before the first plausible one (NaN, beyond 1e9 m) move to the origin too.
        for (auto& p : out.points)
          p = Eigen::Vector3f(toFloat(p.x() - origin->x()), toFloat(p.y() - origin->y()),
                              toFloat(p.z() - origin->z()));
      }
    }
    const Eigen::Vector3d o = origin.value_or(Eigen::Vector3d::Zero());
    out.points.emplace_back(toFloat(x - o.x()), toFloat(y - o.y()), toFloat(z - o.z()));
    if (fi.index >= 0) out.intensity.push_back(toFloat(intensity));
    // Labels are whole non-negative numbers; anything else reads as 0 (background).
    if (fl.index >= 0)
      out.label.push_back(label >= 0 && label < 4.0e9 ? static_cast<std::uint32_t>(label) : 0u);
  };
  auto type = [&](const Field& f) { return h.types[static_cast<std::size_t>(f.index)][0]; };
  auto size = [&](const Field& f) { return h.sizes[static_cast<std::size_t>(f.index)]; };
  if (h.data == "ascii") {
    std::size_t width = 0;
    for (const std::size_t c : h.counts) width += c;
    std::vector<double> values(width);
    const char* text = reinterpret_cast<const char*>(m.data());
    std::size_t pos = h.data_offset, line_no = 0;
    while (out.points.size() < n && pos < m.size()) {
      std::size_t end = pos;
      while (end < m.size() && text[end] != '\n') ++end;
      ++line_no;
      std::size_t k = 0, q = pos;
      while (q < end) {
        while (q < end && (text[q] == ' ' || text[q] == '\t' || text[q] == '\r')) ++q;
        if (q >= end) break;
        std::size_t e = q;
        while (e < end && text[e] != ' ' && text[e] != '\t' && text[e] != '\r') ++e;
        double v = 0;
        const auto r = std::from_chars(text + q, text + e, v);
        if (k >= width || r.ptr != text + e)
          throw InputError(
              fmt::format("{}: PCD ascii data line {} (offset {}): expected {} numbers", file,
                          line_no, pos, width));
        values[k++] = v;
        q = e;
      }
      if (k != 0 && k != width)
        throw InputError(
            fmt::format("{}: PCD ascii data line {} (offset {}): {} numbers, expected {}", file,
                        line_no, pos, k, width));
      if (k == width)
        add(values[fx.column], values[fy.column], values[fz.column],
            fi.index >= 0 ? values[fi.column] : 0, fl.index >= 0 ? values[fl.column] : 0);
      pos = end + 1;
    }
    if (out.points.size() < n)
      throw InputError(fmt::format("{}: PCD header says {} points but the ascii data has {}", file,
                                   n, out.points.size()));
  } else if (h.data == "binary") {
    const std::size_t step = h.pointStep();
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* p = m.data() + h.data_offset + i * step;
      add(valueAt(p + fx.offset, type(fx), size(fx)), valueAt(p + fy.offset, type(fy), size(fy)),
          valueAt(p + fz.offset, type(fz), size(fz)),
          fi.index >= 0 ? valueAt(p + fi.offset, type(fi), size(fi)) : 0,
          fl.index >= 0 ? valueAt(p + fl.offset, type(fl), size(fl)) : 0);
    }
  } else {
    const auto compressed = m.get<std::uint32_t>(h.data_offset, "PCD compressed size");
    const std::size_t raw_size = n * h.pointStep();
    std::vector<std::uint8_t> raw(raw_size);
    if (raw_size > 0 && pcl::lzfDecompress(m.data() + h.data_offset + 8, compressed, raw.data(),
                                           static_cast<unsigned>(raw_size)) != raw_size)
      throw InputError(
          fmt::format("{}: the PCD compressed block at offset {} does not unpack to "
                      "{} bytes (corrupt LZF data)",
                      file, h.data_offset + 8, raw_size));
    // Field-major: each field's values for all points, one block after the other.
    auto at = [&](const Field& f, std::size_t i) {
      std::size_t block = 0;
      for (int k = 0; k < f.index; ++k)
        block += h.sizes[static_cast<std::size_t>(k)] * h.counts[static_cast<std::size_t>(k)] * n;
      const std::size_t stride = size(f) * h.counts[static_cast<std::size_t>(f.index)];
      return valueAt(raw.data() + block + i * stride, type(f), size(f));
    };
    for (std::size_t i = 0; i < n; ++i)
      add(at(fx, i), at(fy, i), at(fz, i), fi.index >= 0 ? at(fi, i) : 0,
          fl.index >= 0 ? at(fl, i) : 0);
  }
  return out;
}

}  // namespace hmr
