#include "hmr/io/point_cloud.h"

#include <fmt/format.h>
#include <pcl/PCLPointCloud2.h>
#include <pcl/console/print.h>
#include <pcl/io/pcd_io.h>

#include <cmath>
#include <cstring>
#include <limits>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"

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

const pcl::PCLPointField* field(const pcl::PCLPointCloud2& c, const char* name) {
  for (const auto& f : c.fields) {
    if (f.name == name) return &f;
  }
  return nullptr;
}

float readAsFloat(const std::uint8_t* p, std::uint8_t type) {
  switch (type) {
    case pcl::PCLPointField::FLOAT32: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case pcl::PCLPointField::FLOAT64: {
      double v;
      std::memcpy(&v, p, 8);
      // Beyond float's range is not a coordinate: infinity (dropped as non-finite).
      if (std::abs(v) > std::numeric_limits<float>::max())
        return std::numeric_limits<float>::infinity();
      return static_cast<float>(v);
    }
    case pcl::PCLPointField::UINT8:
      return *p;
    case pcl::PCLPointField::UINT16: {
      std::uint16_t v;
      std::memcpy(&v, p, 2);
      return v;
    }
    case pcl::PCLPointField::UINT32: {
      std::uint32_t v;
      std::memcpy(&v, p, 4);
      return static_cast<float>(v);
    }
    case pcl::PCLPointField::INT32: {
      std::int32_t v;
      std::memcpy(&v, p, 4);
      return static_cast<float>(v);
    }
    default:
      return 0.0f;
  }
}

}  // namespace

void writePcd(const std::filesystem::path& path, const PointCloud& cloud) {
  const bool has_label = !cloud.label.empty();
  if ((!cloud.intensity.empty() && cloud.intensity.size() != cloud.size()) ||
      (has_label && cloud.label.size() != cloud.size())) {
    throw InputError(
        fmt::format("{}: intensity/label counts differ from the point count", path.string()));
  }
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
  writeFileAtomically(path, [&](const std::filesystem::path& temp) {
    pcl::PCDWriter writer;
    if (writer.writeBinary(temp.string(), c) != 0)
      throw IoError(fmt::format("{}: PCL could not write the PCD", temp.string()));
  });
}

PointCloud readPcd(const std::filesystem::path& path) {
  const std::string file = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(file + ": no such file");
  pcl::console::setVerbosityLevel(pcl::console::L_ALWAYS);
  pcl::PCLPointCloud2 c;
  pcl::PCDReader reader;
  int rc = -1;
  try {
    rc = reader.read(file, c);
  } catch (const std::exception& e) {
    throw InputError(fmt::format("{}: not a readable PCD file: {}", file, e.what()));
  }
  if (rc != 0)
    throw InputError(fmt::format("{}: not a readable PCD file (PCL error {})", file, rc));
  const auto* fx = field(c, "x");
  const auto* fy = field(c, "y");
  const auto* fz = field(c, "z");
  if (fx == nullptr || fy == nullptr || fz == nullptr)
    throw InputError(file + ": PCD lacks x, y or z fields");
  const auto* fi = field(c, "intensity");
  const auto* fl = field(c, "label");
  const std::size_t n = static_cast<std::size_t>(c.width) * c.height;
  if (c.data.size() < n * c.point_step)
    throw InputError(file + ": PCD data is shorter than its header says");
  PointCloud out;
  out.points.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* p = c.data.data() + i * c.point_step;
    out.points.emplace_back(readAsFloat(p + fx->offset, fx->datatype),
                            readAsFloat(p + fy->offset, fy->datatype),
                            readAsFloat(p + fz->offset, fz->datatype));
    if (fi != nullptr) out.intensity.push_back(readAsFloat(p + fi->offset, fi->datatype));
    if (fl != nullptr) {
      // Labels are whole non-negative numbers; anything else reads as 0 (background).
      const float l = readAsFloat(p + fl->offset, fl->datatype);
      out.label.push_back(l >= 0 && l < 4.0e9f ? static_cast<std::uint32_t>(l) : 0u);
    }
  }
  return out;
}

}  // namespace hmr
