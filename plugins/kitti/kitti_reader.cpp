// KITTI velodyne scans: `velodyne/{id}.bin`, float32 x, y, z, reflectance per point. When the
// dataset's `label_2/{id}.txt` and `calib/{id}.txt` sit beside the velodyne folder, the
// Pedestrian and Person_sitting boxes (camera frame) become boxes in the LiDAR frame:
// x_velo = Tr_velo_to_cam^-1 R0_rect^-1 x_rect, the centre lifted by half the height (KITTI
// locations are bottom centres), length along the heading (ry about the camera's y axis).
// Without them, a boxes JSON beside the scan (`<id>.boxes.json`, hmr/frame/boxes.h: our Argoverse 2
// export in this layout) gives the persons.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>

#include "hmr/core/error.h"
#include "hmr/frame/boxes.h"
#include "hmr/frame/reader.h"

namespace hmr {
namespace {

std::vector<double> calibRow(const std::filesystem::path& path, const std::string& key,
                             std::size_t count) {
  std::ifstream in(path);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.rfind(key + ":", 0) != 0) continue;
    std::istringstream ls(line.substr(key.size() + 1));
    std::vector<double> v;
    for (double x; ls >> x;) v.push_back(x);
    if (v.size() != count ||
        !std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); }))
      throw InputError(fmt::format("{}: line {}: {} needs {} numbers, found {}", path.string(),
                                   line_no, key, count, v.size()));
    return v;
  }
  throw InputError(fmt::format("{}: no '{}:' line", path.string(), key));
}

// velo_from_rect as a 4x4 transform.
Eigen::Isometry3d veloFromRect(const std::filesystem::path& calib) {
  const auto r0 = calibRow(calib, "R0_rect", 9);
  const auto tr = calibRow(calib, "Tr_velo_to_cam", 12);
  Eigen::Matrix4d rect_from_cam = Eigen::Matrix4d::Identity(),
                  cam_from_velo = Eigen::Matrix4d::Identity();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) rect_from_cam(i, j) = r0[static_cast<std::size_t>(3 * i + j)];
    for (int j = 0; j < 4; ++j) cam_from_velo(i, j) = tr[static_cast<std::size_t>(4 * i + j)];
  }
  const Eigen::Matrix4d rect_from_velo = rect_from_cam * cam_from_velo;
  if (std::abs(rect_from_velo.topLeftCorner<3, 3>().determinant()) < 1e-6)
    throw InputError(calib.string() + ": R0_rect * Tr_velo_to_cam is singular");
  Eigen::Isometry3d out;
  out.matrix() = rect_from_velo.inverse();
  return out;
}

std::vector<PersonAnnotation> readLabels(const std::filesystem::path& labels,
                                         const std::filesystem::path& calib) {
  const Eigen::Isometry3d velo_from_rect = veloFromRect(calib);
  std::ifstream in(labels);
  if (!in) throw InputError(labels.string() + ": cannot open");
  std::vector<PersonAnnotation> out;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    std::istringstream ls(line);
    std::string type;
    ls >> type;
    if (type.empty()) continue;
    double v[14];
    for (double& x : v) ls >> x;
    if (!ls)
      throw InputError(fmt::format("{}: line {}: a KITTI label needs a type and 14 numbers",
                                   labels.string(), line_no));
    if (type != "Pedestrian" && type != "Person_sitting") continue;
    const double h = v[7], w = v[8], l = v[9], ry = v[13];
    if (!(h > 0 && w > 0 && l > 0))
      throw InputError(fmt::format("{}: line {}: box size {} {} {} is not positive",
                                   labels.string(), line_no, h, w, l));
    PersonAnnotation a;
    a.id = static_cast<int>(out.size()) + 1;
    Box3 box;
    box.center = velo_from_rect * Eigen::Vector3d(v[10], v[11] - h / 2, v[12]);
    const Eigen::Vector3d heading =
        velo_from_rect.linear() * Eigen::Vector3d(std::cos(ry), 0, -std::sin(ry));
    box.yaw = std::atan2(heading.y(), heading.x());
    box.size = Eigen::Vector3d(l, w, h);
    a.box = box;
    out.push_back(a);
  }
  return out;
}

class KittiReader final : public FrameReader {
 public:
  std::string name() const override { return "kitti"; }
  std::vector<std::string> extensions() const override { return {".bin"}; }
  int score(const std::filesystem::path& path, std::string_view head) const override {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (ec || size == 0 || size % 16 != 0) return 0;
    // Plausible float32 points: finite, within 1 km, reflectance in [0, 255].
    for (std::size_t i = 0; i + 16 <= head.size() && i < 64 * 16; i += 16) {
      float p[4];
      std::memcpy(p, head.data() + i, 16);
      for (int k = 0; k < 3; ++k) {
        if (std::isfinite(p[k]) && std::abs(p[k]) > 1000) return 0;
      }
      if (std::isfinite(p[3]) && (p[3] < 0 || p[3] > 255)) return 0;
    }
    return 5;
  }
  Frame read(const std::filesystem::path& path, const ReadOptions& options) const override {
    const MappedFile m(path);
    if (m.size() % 16 != 0)
      throw InputError(fmt::format(
          "{}: {} bytes is not a whole number of 16-byte points (x, y, z, reflectance float32); "
          "the last point starts at offset {}",
          path.string(), m.size(), m.size() / 16 * 16));
    const std::size_t n = m.size() / 16;
    CloudBuilder b(path, n, options, true);
    for (std::size_t i = 0; i < n; ++i) {
      float p[4];
      std::memcpy(p, m.data() + 16 * i, 16);
      b.add(p[0], p[1], p[2], p[3]);
    }
    Frame frame = b.finish(name());
    const std::filesystem::path root = path.parent_path().parent_path();
    const std::string id = path.stem().string();
    const auto labels = root / "label_2" / (id + ".txt");
    const auto calib = root / "calib" / (id + ".txt");
    std::error_code ec;
    if (std::filesystem::is_regular_file(labels, ec)) {
      if (!std::filesystem::is_regular_file(calib, ec))
        throw InputError(fmt::format("{}: labels need the calibration {}, which is missing",
                                     labels.string(), calib.string()));
      frame.persons = readLabels(labels, calib);
    } else if (const auto boxes = boxesJsonBeside(path);
               std::filesystem::is_regular_file(boxes, ec)) {
      frame.persons = readBoxesJson(boxes);  // e.g. an Argoverse 2 sweep in this layout
    }
    return frame;
  }
};

// The KITTI object layout as users hold it: `training/` or `testing/` with `velodyne/*.bin`
// (and `label_2/`, `calib/`, optionally `image_2/`), given as that folder or as the dataset
// root (then `training/` is taken, else `testing/`). The reader adds the labels of each scan.
class KittiLayout final : public DatasetLayout {
 public:
  std::string name() const override { return "kitti"; }
  int score(const std::filesystem::path& dir) const override { return split(dir).empty() ? 0 : 9; }
  std::vector<FrameRef> frames(const std::filesystem::path& dir) const override {
    const std::filesystem::path velodyne = split(dir) / "velodyne";
    std::vector<FrameRef> out;
    std::error_code ec;
    for (const auto& e : std::filesystem::directory_iterator(velodyne, ec)) {
      if (e.path().extension() != ".bin" || !e.is_regular_file(ec)) continue;
      out.push_back({e.path(), e.path().stem().string(), {}});
    }
    std::sort(out.begin(), out.end(),
              [](const FrameRef& a, const FrameRef& b) { return naturalLess(a.id, b.id); });
    if (out.empty()) throw InputError(velodyne.string() + ": no .bin scans");
    return out;
  }

 private:
  // The split folder holding velodyne/ next to label_2/ or calib/ (empty: not this layout).
  static std::filesystem::path split(const std::filesystem::path& dir) {
    std::error_code ec;
    const auto is = [&](const std::filesystem::path& d) {
      return std::filesystem::is_directory(d / "velodyne", ec) &&
             (std::filesystem::is_directory(d / "label_2", ec) ||
              std::filesystem::is_directory(d / "calib", ec));
    };
    if (is(dir)) return dir;
    for (const char* sub : {"training", "testing"}) {
      if (is(dir / sub)) return dir / sub;
    }
    return {};
  }
};

}  // namespace

void registerPlugin_kitti(ReaderRegistry& registry) {
  registry.add(std::make_unique<KittiReader>());
  registry.add(std::make_unique<KittiLayout>());
}

}  // namespace hmr
