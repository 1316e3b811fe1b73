// Dataset layouts (REFERENCE.md, "Dataset layouts"), each a folder turned into ordered frames
// with their annotations. Annotation files are read when the frame is, so a bad one is reported
// with its frame (and, in a sequence run, skipped with it).
//
//   hmr-scene      `hmr synth scene` output: frame_N.pcd + frame_N.gt.json (boxes, ground truth)
//   human-m3       {scene}/pointcloud/{t:06d}.pcd + {scene}/smpl_estimated/{t}.json
//                  ({person id: {global_orient 3, body_pose 63|69, transl 3, betas 10}}); the
//                  folder may be a scene or a split/dataset folder holding scenes
//   lidarhuman26m  labels/3d/segment/{seq}/{i}.ply (one segmented person) +
//                  labels/3d/pose/{seq}/{i}.json ({beta 10, pose 72, trans 3})
//   waymo          pointcloud/{ts}.pcd + keypoints_3d/{ts}.json (the reference's per-frame
//                  export): {"persons": [{"id", "box": {"center", "size", "yaw"} (optional),
//                  "keypoints": {"nose": [x, y, z], "left_shoulder": ..., ...}}]}, Waymo's 14
//                  keypoint names; they feed the fit (Smplify-Cloud pseudo-labels)
//   sustechpoints  {scene}/lidar/{frame}.pcd + {scene}/label/{frame}.json (SUSTechPOINTS boxes)
//   sloper4d       sloper4d.json (our documented export of the per-sequence pickle, README):
//                  {"format": "sloper4d-export", "version": 1, "frames": [{"cloud": relative
//                  path of the person's points, "pose" 72, "trans" 3, "betas" 10}]}
#include <fmt/format.h>

#include <charconv>
#include <nlohmann/json.hpp>

#include "hmr/body/keypoints.h"
#include "hmr/core/error.h"
#include "hmr/frame/boxes.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

namespace fs = std::filesystem;

bool isDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec);
}

// Our own synthetic scenes: ground truth boxes and bodies (never fed to the engine).
class HmrSceneLayout final : public DatasetLayout {
 public:
  std::string name() const override { return "hmr-scene"; }
  int score(const fs::path& dir) const override {
    std::error_code ec;
    return fs::is_regular_file(dir / "frame_000000.gt.json", ec) ? 10 : 0;
  }
  std::vector<FrameRef> frames(const fs::path& dir) const override {
    return pairedFrames(dir, dir, ".gt.json", "", [](const fs::path& ann, Frame& frame) {
      const nlohmann::json gt = readJsonFile(ann);
      if (!gt.contains("persons") || !gt["persons"].is_array())
        throw InputError(ann.string() + ": key 'persons' (array) is missing");
      for (const auto& p : gt["persons"]) {
        PersonAnnotation a;
        a.id = jsonInt(p, "id", 0, ann.string() + ": person");
        const std::string what = fmt::format("{}: person {}", ann.string(), a.id);
        if (p.contains("box")) a.box = boxFromJson(p["box"], what);
        a.params = bodyParamsFromJson(p, what);
        a.num_points = jsonInt(p, "num_points", -1, what);
        frame.persons.push_back(a);
      }
    });
  }
};

class HumanM3Layout final : public DatasetLayout {
 public:
  std::string name() const override { return "human-m3"; }
  int score(const fs::path& dir) const override { return scenes(dir).empty() ? 0 : 8; }
  std::vector<FrameRef> frames(const fs::path& dir) const override {
    std::vector<FrameRef> out;
    for (const fs::path& scene : scenes(dir)) {
      std::string prefix = fs::relative(scene, dir).generic_string();
      prefix = prefix == "." ? "" : prefix + "/";
      auto f = pairedFrames(
          scene / "pointcloud", scene / "smpl_estimated", ".json", prefix,
          [](const fs::path& ann, Frame& frame) {
            const nlohmann::json j = readJsonFile(ann);
            if (!j.is_object())
              throw InputError(ann.string() + ": expected {person id: parameters}");
            for (const auto& [id, params] : j.items()) {
              PersonAnnotation a;
              const char* end = id.data() + id.size();
              const auto [at, ec] = std::from_chars(id.data(), end, a.id);
              if (id.empty() || ec != std::errc() || at != end || a.id < 0)
                throw InputError(fmt::format("{}: person id '{}' is not a non-negative integer",
                                             ann.string(), id));
              a.params = bodyParamsFromJson(params, ann.string() + ": person " + id);
              frame.persons.push_back(a);
            }
          });
      out.insert(out.end(), f.begin(), f.end());
    }
    return out;
  }

 private:
  static bool isScene(const fs::path& d) {
    return isDir(d / "pointcloud") && isDir(d / "smpl_estimated");
  }
  // The folder itself, or scene folders up to two levels below (split/scene).
  static std::vector<fs::path> scenes(const fs::path& dir) {
    if (isScene(dir)) return {dir};
    std::vector<fs::path> out;
    std::error_code ec;
    for (auto it = fs::recursive_directory_iterator(dir, ec);
         it != fs::recursive_directory_iterator(); it.increment(ec)) {
      if (it.depth() > 1) {
        it.disable_recursion_pending();
        continue;
      }
      if (it->is_directory() && isScene(it->path())) {
        out.push_back(it->path());
        it.disable_recursion_pending();
      }
    }
    std::sort(out.begin(), out.end(), [](const auto& a, const auto& b) {
      return naturalLess(a.generic_string(), b.generic_string());
    });
    return out;
  }
};

class LidarHuman26MLayout final : public DatasetLayout {
 public:
  std::string name() const override { return "lidarhuman26m"; }
  int score(const fs::path& dir) const override {
    return isDir(dir / "labels/3d/segment") && isDir(dir / "labels/3d/pose") ? 8 : 0;
  }
  std::vector<FrameRef> frames(const fs::path& dir) const override {
    std::vector<fs::path> seqs;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir / "labels/3d/segment", ec)) {
      if (e.is_directory()) seqs.push_back(e.path());
    }
    std::sort(seqs.begin(), seqs.end(), [](const auto& a, const auto& b) {
      return naturalLess(a.filename().string(), b.filename().string());
    });
    std::vector<FrameRef> out;
    for (const fs::path& seq : seqs) {
      const std::string id = seq.filename().string();
      auto f = pairedFrames(seq, dir / "labels/3d/pose" / id, ".json", id + "/",
                            [](const fs::path& ann, Frame& frame) {
                              PersonAnnotation a;
                              a.id = 1;
                              a.params = readBodyParams(ann);
                              frame.persons.push_back(a);
                            });
      for (auto& r : f) {
        auto annotate = r.annotate;
        r.annotate = [annotate](Frame& frame) {
          frame.single_person = true;
          if (annotate) annotate(frame);
        };
      }
      out.insert(out.end(), f.begin(), f.end());
    }
    return out;
  }
};

// Waymo's 14 keypoints as SMPL joints (nose and head top have no SMPL joint: the head joint
// takes the head keypoint at a low weight; hips differ in definition, so they weigh less).
struct WaymoJoint {
  const char* name;
  int smpl;
  double weight;
};
constexpr WaymoJoint kWaymoJoints[] = {
    {"left_shoulder", 16, 1},  {"left_elbow", 18, 1},  {"left_wrist", 20, 1},
    {"left_hip", 1, 0.5},      {"left_knee", 4, 1},    {"left_ankle", 7, 1},
    {"right_shoulder", 17, 1}, {"right_elbow", 19, 1}, {"right_wrist", 21, 1},
    {"right_hip", 2, 0.5},     {"right_knee", 5, 1},   {"right_ankle", 8, 1},
    {"head", 15, 0.3},         {"nose", -1, 0}};

class WaymoLayout final : public DatasetLayout {
 public:
  std::string name() const override { return "waymo"; }
  int score(const fs::path& dir) const override {
    return isDir(dir / "pointcloud") && isDir(dir / "keypoints_3d") ? 8 : 0;
  }
  std::vector<FrameRef> frames(const fs::path& dir) const override {
    return pairedFrames(
        dir / "pointcloud", dir / "keypoints_3d", ".json", "",
        [](const fs::path& ann, Frame& frame) {
          const nlohmann::json j = readJsonFile(ann);
          if (!j.contains("persons") || !j["persons"].is_array())
            throw InputError(ann.string() + ": key 'persons' (array) is missing");
          for (const auto& p : j["persons"]) {
            PersonAnnotation a;
            a.id = jsonInt(p, "id", static_cast<int>(frame.persons.size()) + 1,
                           ann.string() + ": person");
            const std::string what = fmt::format("{}: person {}", ann.string(), a.id);
            if (p.contains("box")) a.box = boxFromJson(p["box"], what);
            if (p.contains("keypoints")) {
              if (!p["keypoints"].is_object())
                throw InputError(what + ": 'keypoints' must map keypoint names to [x, y, z]");
              for (const auto& [key, value] : p["keypoints"].items()) {
                const WaymoJoint* joint = nullptr;
                for (const auto& w : kWaymoJoints) {
                  if (key == w.name) joint = &w;
                }
                if (joint == nullptr)
                  throw InputError(fmt::format("{}: unknown keypoint '{}'", what, key));
                if (joint->smpl < 0) continue;
                a.keypoints.positions.row(joint->smpl) =
                    keypointFromJson(value, fmt::format("{}: keypoint '{}'", what, key))
                        .transpose();
                a.keypoints.weight[static_cast<std::size_t>(joint->smpl)] = joint->weight;
              }
            }
            frame.persons.push_back(a);
          }
        });
  }
};

// SUSTechPOINTS scenes as that annotation tool keeps them: <scene>/lidar/<frame>.pcd with
// <scene>/label/<frame>.json (boxes; hmr/frame/boxes.h). The PCD reader adds the labels.
class SustechPointsLayout final : public DatasetLayout {
 public:
  std::string name() const override { return "sustechpoints"; }
  int score(const fs::path& dir) const override {
    return isDir(dir / "lidar") && isDir(dir / "label") ? 8 : 0;
  }
  std::vector<FrameRef> frames(const fs::path& dir) const override {
    return pairedFrames(dir / "lidar", dir / "label", ".json", "",
                        [](const fs::path& label, Frame& frame) {
                          frame.persons = readSustechLabels(label);  // as the reader does
                          countPointsInBoxes(frame.cloud, frame.persons);
                        });
  }
};

class Sloper4dLayout final : public DatasetLayout {
 public:
  std::string name() const override { return "sloper4d"; }
  int score(const fs::path& dir) const override {
    std::error_code ec;
    return fs::is_regular_file(dir / "sloper4d.json", ec) ? 9 : 0;
  }
  std::vector<FrameRef> frames(const fs::path& dir) const override {
    std::vector<FrameRef> out;
    withJsonErrors((dir / "sloper4d.json").string(), [&] { out = readIndex(dir); });
    return out;
  }

 private:
  static std::vector<FrameRef> readIndex(const fs::path& dir) {
    const fs::path index = dir / "sloper4d.json";
    const nlohmann::json j = readJsonFile(index);
    if (j.value("format", "") != "sloper4d-export" || jsonInt(j, "version", 0, index.string()) != 1)
      throw InputError(index.string() +
                       ": expected \"format\": \"sloper4d-export\", \"version\": 1");
    if (!j.contains("frames") || !j["frames"].is_array())
      throw InputError(index.string() + ": key 'frames' (array) is missing");
    std::vector<FrameRef> out;
    std::size_t i = 0;
    for (const auto& f : j["frames"]) {
      const std::string what = fmt::format("{}: frames[{}]", index.string(), i);
      if (!f.contains("cloud") || !f["cloud"].is_string())
        throw InputError(what + ": key 'cloud' (path) is missing");
      const BodyParams params = bodyParamsFromJson(f, what);
      out.push_back(
          {dir / f["cloud"].get<std::string>(), fmt::format("{:06d}", i), [params](Frame& frame) {
             frame.single_person = true;
             PersonAnnotation a;
             a.id = 1;
             a.params = params;
             frame.persons.push_back(a);
           }});
      ++i;
    }
    return out;
  }
};

}  // namespace

void registerPlugin_datasets(ReaderRegistry& registry) {
  registry.add(std::make_unique<HmrSceneLayout>());
  registry.add(std::make_unique<HumanM3Layout>());
  registry.add(std::make_unique<LidarHuman26MLayout>());
  registry.add(std::make_unique<WaymoLayout>());
  registry.add(std::make_unique<Sloper4dLayout>());
  registry.add(std::make_unique<SustechPointsLayout>());
}

}  // namespace hmr
