#include "hmr/scene/track_export.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>

#include "hmr/body/rotation.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/io/npy.h"
#include "hmr/scene/pipeline.h"

namespace hmr {
namespace {

Eigen::Quaterniond quaternionOf(const Eigen::Vector3d& axis_angle) {
  return Eigen::Quaterniond(axisAngleToMatrix(axis_angle));
}

}  // namespace

BodyParams interpolateBody(const BodyParams& a, const BodyParams& b, double s) {
  BodyParams p = a;
  for (int j = 0; j < kNumJoints; ++j) {
    const Eigen::Quaterniond q =
        quaternionOf(a.pose.row(j).transpose()).slerp(s, quaternionOf(b.pose.row(j).transpose()));
    p.pose.row(j) = matrixToAxisAngle(q.toRotationMatrix()).transpose();
  }
  p.transl = (1 - s) * a.transl + s * b.transl;
  p.betas = (1 - s) * a.betas + s * b.betas;
  return p;
}

TrackMotion trackMotion(std::string sequence, int track_id,
                        const std::vector<std::pair<std::size_t, BodyParams>>& seen,
                        const std::vector<std::string>& frame_ids, Eigen::VectorXd betas,
                        double framerate) {
  TrackMotion m;
  m.sequence = std::move(sequence);
  m.track_id = track_id;
  m.framerate = framerate;
  m.betas = std::move(betas);
  if (seen.empty()) return m;
  if (m.betas.size() == 0) {  // no track shape: the median of the frames' betas
    m.betas = seen[0].second.betas;
    for (Eigen::Index c = 0; c < m.betas.size(); ++c) {
      std::vector<double> v;
      for (const auto& [at, b] : seen) v.push_back(b.betas(c));
      std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
      m.betas(c) = v[v.size() / 2];
    }
  }
  for (std::size_t k = 0; k < seen.size(); ++k) {
    if (k > 0) {
      const std::size_t gap = seen[k].first - seen[k - 1].first;
      for (std::size_t g = 1; g < gap; ++g) {
        m.frames.push_back(frame_ids.at(seen[k - 1].first + g));
        m.observed.push_back(false);
        m.bodies.push_back(interpolateBody(seen[k - 1].second, seen[k].second,
                                           static_cast<double>(g) / static_cast<double>(gap)));
      }
    }
    m.frames.push_back(frame_ids.at(seen[k].first));
    m.observed.push_back(true);
    m.bodies.push_back(seen[k].second);
  }
  return m;
}

std::vector<TrackMotion> readTrackMotions(const std::filesystem::path& results_dir,
                                          double framerate) {
  const std::filesystem::path file = results_dir / "tracks.json";
  const nlohmann::json tracks = readJsonFile(file);
  if (!tracks.is_object() || tracks.value("format", "") != "hmr-tracks")
    throw InputError(
        fmt::format("{}: not a tracks file (format 'hmr-tracks' expected; hmr run "
                    "writes it for a sequence)",
                    file.string()));
  std::vector<TrackMotion> out;
  std::map<std::string, FrameResult> cache;
  const auto frameResult = [&](const std::string& id) -> const FrameResult& {
    auto it = cache.find(id);
    if (it == cache.end()) {
      const std::filesystem::path f = results_dir / (id + ".json");
      it = cache.emplace(id, frameResultFromJson(readJsonFile(f), f.string())).first;
    }
    return it->second;
  };
  withJsonErrors(file.string(), [&] {
    for (const auto& seq : tracks.at("sequences")) {
      const auto frame_ids = seq.at("frames").get<std::vector<std::string>>();
      std::map<std::string, std::size_t> position;
      for (std::size_t i = 0; i < frame_ids.size(); ++i) position[frame_ids[i]] = i;
      for (const auto& t : seq.at("tracks")) {
        const int track_id = t.at("track_id").get<int>();
        const Eigen::VectorXd betas =
            Eigen::Map<const Eigen::VectorXd>(t.at("betas").get<std::vector<double>>().data(),
                                              static_cast<Eigen::Index>(t.at("betas").size()));
        std::vector<std::pair<std::size_t, BodyParams>> seen;  // (position, body)
        for (const auto& id : t.at("frames")) {
          const std::string frame = id.get<std::string>();
          if (position.count(frame) == 0)
            throw InputError(fmt::format("{}: track {}: frame '{}' is not in the sequence",
                                         file.string(), track_id, frame));
          const FrameResult& r = frameResult(frame);
          const auto p = std::find_if(r.persons.begin(), r.persons.end(), [&](const auto& q) {
            return q.track_id == track_id && q.reconstructed;
          });
          if (p == r.persons.end())
            throw InputError(
                fmt::format("{}: no reconstructed person of track {} (run hmr run "
                            "on the sequence again)",
                            (results_dir / (frame + ".json")).string(), track_id));
          BodyParams body = p->params;
          body.transl += r.origin;
          seen.emplace_back(position[frame], body);
        }
        if (seen.empty()) continue;
        out.push_back(trackMotion(seq.at("sequence").get<std::string>(), track_id, seen, frame_ids,
                                  betas, framerate));
      }
    }
  });
  return out;
}

void writeAmassNpz(const std::filesystem::path& path, const TrackMotion& motion) {
  const std::size_t t = motion.bodies.size();
  std::vector<double> poses, trans;
  for (const BodyParams& b : motion.bodies) {
    for (int j = 0; j < kNumJoints; ++j)
      for (int c = 0; c < 3; ++c) poses.push_back(b.pose(j, c));
    for (int c = 0; c < 3; ++c) trans.push_back(b.transl(c));
  }
  NpzArchive npz;
  npz["poses"] = NpyArray::fromValues<double>({t, 3 * kNumJoints}, poses);
  npz["trans"] = NpyArray::fromValues<double>({t, 3}, trans);
  npz["betas"] = NpyArray::fromValues<double>(
      {static_cast<std::size_t>(motion.betas.size())},
      std::vector<double>(motion.betas.data(), motion.betas.data() + motion.betas.size()));
  npz["mocap_framerate"] = NpyArray::fromValues<double>({}, {motion.framerate});
  npz["gender"] = NpyArray::fromString("neutral");
  writeNpz(path, npz);
}

std::string trackBvh(const TrackMotion& motion, const BodyModel& model) {
  const JointPositions rest = model.restJoints(motion.betas);
  const auto& parents = model.data().parents;
  std::vector<std::vector<int>> children(kNumJoints);
  for (int j = 1; j < kNumJoints; ++j) children[static_cast<std::size_t>(parents[j])].push_back(j);
  std::string text = "HIERARCHY\n";
  std::vector<int> order;  // joints in file order (their channels' order in a frame line)
  const auto joint = [&](const auto& self, int j, int depth) -> void {
    const std::string pad(static_cast<std::size_t>(2 * depth), ' ');
    const Eigen::Vector3d offset =
        j == 0 ? Eigen::Vector3d(rest.row(0).transpose())
               : Eigen::Vector3d((rest.row(j) - rest.row(parents[j])).transpose());
    text += fmt::format("{}{} {}\n{}{{\n", pad, j == 0 ? "ROOT" : "JOINT", kSmplJointNames[j], pad);
    text +=
        fmt::format("{}  OFFSET {:.6f} {:.6f} {:.6f}\n", pad, offset.x(), offset.y(), offset.z());
    text += fmt::format("{}  CHANNELS {}\n", pad,
                        j == 0 ? "6 Xposition Yposition Zposition Zrotation Yrotation Xrotation"
                               : "3 Zrotation Yrotation Xrotation");
    order.push_back(j);
    for (const int c : children[static_cast<std::size_t>(j)]) self(self, c, depth + 1);
    if (children[static_cast<std::size_t>(j)].empty())
      text += fmt::format("{}  End Site\n{}  {{\n{}    OFFSET 0 0 0\n{}  }}\n", pad, pad, pad, pad);
    text += pad + "}\n";
  };
  joint(joint, 0, 0);
  text += fmt::format("MOTION\nFrames: {}\nFrame Time: {:.8f}\n", motion.bodies.size(),
                      1.0 / motion.framerate);
  constexpr double kDegrees = 180 / std::numbers::pi;
  for (const BodyParams& b : motion.bodies) {
    std::string line;
    for (const int j : order) {
      if (j == 0)
        line += fmt::format("{:.6f} {:.6f} {:.6f} ", b.transl.x(), b.transl.y(), b.transl.z());
      // R = Rz(a) Ry(b) Rx(c), as the channels list them.
      const Eigen::Vector3d zyx = axisAngleToMatrix(b.pose.row(j).transpose()).eulerAngles(2, 1, 0);
      line += fmt::format("{:.6f} {:.6f} {:.6f} ", kDegrees * zyx(0), kDegrees * zyx(1),
                          kDegrees * zyx(2));
    }
    line.back() = '\n';
    text += line;
  }
  return text;
}

void writeTrackBvh(const std::filesystem::path& path, const TrackMotion& motion,
                   const BodyModel& model) {
  writeFileAtomically(path, trackBvh(motion, model));
}

std::filesystem::path writeTrackMotionFiles(const std::filesystem::path& dir,
                                            const TrackMotion& motion, const BodyModel& model) {
  std::string stem = motion.sequence;
  std::replace(stem.begin(), stem.end(), '/', '_');
  stem += fmt::format("{}track_{}", stem.empty() ? "" : "_", motion.track_id);
  const std::filesystem::path path = dir / stem;
  writeAmassNpz(dir / (stem + ".npz"), motion);
  writeTrackBvh(dir / (stem + ".bvh"), motion, model);
  return path;
}

}  // namespace hmr
