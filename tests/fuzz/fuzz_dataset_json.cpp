// Dataset annotation JSON (hmr-scene ground truth, Human-M3 bodies, LiDARHuman26M poses, Waymo
// keypoints, the SLOPER4D export index): the input becomes each layout's annotation file beside
// a valid frame.
#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "hmr/io/point_cloud.h"
#include "hmr/plugins/builtin_readers.h"

namespace {

const std::filesystem::path& frameFile() {
  static const std::filesystem::path p = [] {
    hmr::PointCloud c;
    c.points = {{1, 2, 3}, {4, 5, 6}};
    const auto path = hmr::fuzz::scratchDir() / "frame.pcd";
    hmr::writePcd(path, c);
    return path;
  }();
  return p;
}

// LiDARHuman26M's segmented persons are PLY files.
const std::filesystem::path& plyFrameFile() {
  static const std::filesystem::path p = [] {
    const char text[] =
        "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\n"
        "property float z\nend_header\n1 2 3\n4 5 6\n";
    return hmr::fuzz::writeScratch("frame.ply", reinterpret_cast<const std::uint8_t*>(text),
                                   sizeof(text) - 1);
  }();
  return p;
}

void annotateAll(const std::filesystem::path& dir) {
  hmr::fuzz::acceptBadInput([&] {
    for (const hmr::FrameRef& ref : hmr::enumerateFrames(dir)) {
      hmr::Frame f;
      if (ref.annotate) ref.annotate(f);
    }
  });
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  hmr::builtinReaders();  // enumerateFrames finds the layouts in ReaderRegistry::global()
  namespace fs = std::filesystem;
  const fs::path root = hmr::fuzz::scratchDir() / "datasets";
  const std::pair<const char*, const char*> layouts[] = {
      {"scene/frame_000000.pcd", "scene/frame_000000.gt.json"},
      {"m3/pointcloud/000001.pcd", "m3/smpl_estimated/1.json"},
      {"waymo/pointcloud/5.pcd", "waymo/keypoints_3d/5.json"},
      {"sloper/points/0.pcd", "sloper/sloper4d.json"},
      {"lh26m/labels/3d/segment/seq1/0.ply", "lh26m/labels/3d/pose/seq1/0.json"}};
  for (const auto& [cloud, annotation] : layouts) {
    fs::create_directories((root / cloud).parent_path());
    fs::create_directories((root / annotation).parent_path());
    const bool ply = fs::path(cloud).extension() == ".ply";
    fs::copy_file(ply ? plyFrameFile() : frameFile(), root / cloud,
                  fs::copy_options::overwrite_existing);
    hmr::fuzz::writeScratch(fs::path("datasets") / annotation, data, size);
  }
  for (const char* dir : {"scene", "m3", "waymo", "sloper", "lh26m"}) annotateAll(root / dir);
  return 0;
}
