// PCD frames (ascii, binary, binary_compressed) through hmr::readPcd (which checks the header
// against the file before decoding; see hmr/io/point_cloud.h); NaN/Inf points are dropped and
// counted here. A cloud in a SUSTechPOINTS scene (`<scene>/lidar/<frame>.pcd`) gets the boxes of
// `<scene>/label/<frame>.json` (hmr/frame/boxes.h).
#include "hmr/frame/boxes.h"
#include "hmr/frame/reader.h"
#include "hmr/io/point_cloud.h"

namespace hmr {
namespace {

class PcdReader final : public FrameReader {
 public:
  std::string name() const override { return "pcd"; }
  std::vector<std::string> extensions() const override { return {".pcd"}; }
  int score(const std::filesystem::path&, std::string_view head) const override {
    for (const char* key : {"\nFIELDS ", "\nVERSION ", "# .PCD"}) {
      if (head.find(key) != std::string_view::npos) return 10;
    }
    return head.rfind("VERSION", 0) == 0 || head.rfind("FIELDS", 0) == 0 ? 10 : 0;
  }
  Frame read(const std::filesystem::path& path, const ReadOptions& options) const override {
    const PointCloud raw = readPcd(path, options.max_points);
    CloudBuilder b(path, raw.size(), options, !raw.intensity.empty(), !raw.label.empty());
    b.setOrigin(raw.origin);  // readPcd chose it (VIEWPOINT or automatic)
    for (std::size_t i = 0; i < raw.size(); ++i) {
      const Eigen::Vector3d p = raw.origin + raw.points[i].cast<double>();
      b.add(p.x(), p.y(), p.z(), raw.intensity.empty() ? 0.0f : raw.intensity[i],
            raw.label.empty() ? 0 : raw.label[i]);
    }
    Frame frame = b.finish(name());
    // A SUSTechPOINTS scene (<scene>/lidar/<frame>.pcd): its label file gives the persons.
    std::error_code ec;
    if (const auto label = sustechLabelFor(path);
        !label.empty() && std::filesystem::is_regular_file(label, ec)) {
      frame.persons = readSustechLabels(label);
      countPointsInBoxes(frame.cloud, frame.persons);
    }
    return frame;
  }
};

}  // namespace

void registerPlugin_pcd(ReaderRegistry& registry) {
  registry.add(std::make_unique<PcdReader>());
}

}  // namespace hmr
