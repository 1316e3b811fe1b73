#include "hmr/sim/pose_sampler.h"

#include <fmt/format.h>

#include <algorithm>
#include <fstream>
#include <map>
#include <numbers>

#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/core/random.h"

namespace hmr {
namespace {

void setLeftRight(BodyParams& p, int left, const Eigen::Vector3d& aa) {
  p.pose.row(left) = aa.transpose();
  p.pose.row(kMirrorJoint[static_cast<std::size_t>(left)]) << aa.x(), -aa.y(), -aa.z();
}

// Arms hanging with a slight elbow bend: the base of the procedural poses.
BodyParams standing(std::mt19937_64& rng) {
  BodyParams p;
  setLeftRight(p, 16, {gaussian(rng, 0.1), gaussian(rng, 0.1), -1.25 + gaussian(rng, 0.08)});
  setLeftRight(p, 18, {0, -0.15 - std::abs(gaussian(rng, 0.15)), 0});
  p.pose.row(18).y() += gaussian(rng, 0.05);
  for (const int k : {3, 6, 9, 12, 15})
    p.pose.row(k) +=
        Eigen::RowVector3d(gaussian(rng, 0.03), gaussian(rng, 0.04), gaussian(rng, 0.02));
  return p;
}

}  // namespace

const char* activityName(Activity a) {
  switch (a) {
    case Activity::kClip:
      return "clip";
    case Activity::kStand:
      return "stand";
    case Activity::kIdle:
      return "idle";
    case Activity::kTurn:
      return "turn";
    case Activity::kGesture:
      return "gesture";
    case Activity::kPhone:
      return "phone";
    case Activity::kCarry:
      return "carry";
    case Activity::kBend:
      return "bend";
    case Activity::kSit:
      return "sit";
  }
  return "?";
}

namespace {

// INDEX.tsv beside the clips (CMU's: file name, tab, the quoted description), if any.
std::map<std::string, std::string> readClipIndex(const std::filesystem::path& dir) {
  std::map<std::string, std::string> index;
  std::ifstream in(dir / "INDEX.tsv");
  std::string line;
  while (std::getline(in, line)) {
    const std::size_t tab = line.find('\t');
    if (tab == std::string::npos) continue;
    std::string text = line.substr(tab + 1);
    std::erase(text, '"');
    index[line.substr(0, tab)] = text;
  }
  return index;
}

std::string activityOf(const std::filesystem::path& file,
                       std::map<std::filesystem::path, std::map<std::string, std::string>>& index) {
  const std::filesystem::path dir = file.parent_path();
  if (!index.contains(dir)) index[dir] = readClipIndex(dir);
  const auto& in_dir = index[dir];
  if (const auto it = in_dir.find(file.filename().string()); it != in_dir.end()) return it->second;
  std::string name = file.stem().string();
  std::erase_if(name, [](char c) { return c >= '0' && c <= '9'; });
  return name;
}

}  // namespace

MotionLibrary MotionLibrary::load(const std::filesystem::path& dir, const BodyModel& model,
                                  const ProgressCallback& progress) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("motion folder '{}' does not exist", dir.string()));
  std::vector<std::filesystem::path> files;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".bvh") files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  MotionLibrary lib;
  std::map<std::filesystem::path, std::map<std::string, std::string>> index;
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (progress && !progress(Progress{i, files.size(), "retargeting motions"}))
      throw Error("cancelled");
    try {
      PoseClip clip = retargetBvh(readBvh(files[i]), model);
      clip.activity = activityOf(files[i], index);
      lib.add(std::move(clip));
    } catch (const InputError& e) {
      logger().warn("skipped a motion clip: {}", e.what());
    }
  }
  if (lib.clips_.empty())
    throw InputError(fmt::format("motion folder '{}' holds no usable .bvh clip", dir.string()));
  return lib;
}

std::size_t MotionLibrary::totalFrames() const {
  std::size_t n = 0;
  for (const auto& c : clips_) n += c.frames.size();
  return n;
}

const char* clipSplitName(ClipSplit s) {
  switch (s) {
    case ClipSplit::kTrain:
      return "train";
    case ClipSplit::kVal:
      return "val";
    case ClipSplit::kTest:
      return "test";
    case ClipSplit::kHeldOut:
      return "held-out";
    case ClipSplit::kFifthTrain:
      return "fifth-train";
    case ClipSplit::kFifthHeldOut:
      return "fifth-held-out";
    case ClipSplit::kAll:
      break;
  }
  return "all";
}

ClipSplit parseClipSplit(const std::string& text, const std::string& what) {
  for (const ClipSplit s :
       {ClipSplit::kAll, ClipSplit::kTrain, ClipSplit::kVal, ClipSplit::kTest, ClipSplit::kHeldOut,
        ClipSplit::kFifthTrain, ClipSplit::kFifthHeldOut}) {
    if (text == clipSplitName(s)) return s;
  }
  throw InputError(fmt::format(
      "{} '{}': expected all, train, val, test, held-out, fifth-train or fifth-held-out", what,
      text));
}

ClipSplit splitOfClip(const PoseClip& clip) {
  const std::string subject = clip.name.substr(0, clip.name.find('_'));
  const auto mentions = [&](const char* word) {
    return clip.activity.find(word) != std::string::npos;
  };
  if (subject == "09" || mentions("run") || mentions("jog") || mentions("dance"))
    return ClipSplit::kTest;
  if (subject == "03") return ClipSplit::kVal;
  return ClipSplit::kTrain;
}

ClipSplit splitOfActivity(Activity a) {
  if (a == Activity::kCarry) return ClipSplit::kTest;
  if (a == Activity::kPhone) return ClipSplit::kVal;
  return ClipSplit::kTrain;
}

bool inSplit(ClipSplit of, ClipSplit split) {
  switch (split) {
    case ClipSplit::kAll:
    case ClipSplit::kFifthTrain:  // every procedural activity (clips go by index)
    case ClipSplit::kFifthHeldOut:
      return true;
    case ClipSplit::kHeldOut:
      return of == ClipSplit::kVal || of == ClipSplit::kTest;
    default:
      return of == split;
  }
}

PoseSampler::PoseSampler(const MotionLibrary* library, int num_betas, PoseSamplerOptions options)
    : library_(library), num_betas_(num_betas), options_(options) {
  for (const Activity a : {Activity::kStand, Activity::kIdle, Activity::kTurn, Activity::kGesture,
                           Activity::kPhone, Activity::kCarry, Activity::kBend, Activity::kSit}) {
    if (inSplit(splitOfActivity(a), options_.clips)) kinds_.push_back(a);
  }
  if (library_ == nullptr) return;
  const bool fifth =
      options_.clips == ClipSplit::kFifthTrain || options_.clips == ClipSplit::kFifthHeldOut;
  for (std::size_t i = 0; i < library_->clips().size(); ++i) {
    const bool in = fifth ? (i % 5 == 2) == (options_.clips == ClipSplit::kFifthHeldOut)
                          : inSplit(splitOfClip(library_->clips()[i]), options_.clips);
    if (in) clips_.push_back(i);
  }
}

BodyParams PoseSampler::procedural(Activity activity, std::mt19937_64& rng) const {
  BodyParams p = standing(rng);
  switch (activity) {
    case Activity::kClip:
    case Activity::kStand:
      break;
    case Activity::kIdle:  // weight on one leg, relaxed spine
      p.pose.row(1) +=
          Eigen::RowVector3d(gaussian(rng, 0.05), gaussian(rng, 0.1), 0.08 + gaussian(rng, 0.04));
      p.pose.row(2) +=
          Eigen::RowVector3d(gaussian(rng, 0.05), gaussian(rng, 0.1), 0.04 + gaussian(rng, 0.04));
      p.pose.row(5).x() += std::abs(gaussian(rng, 0.15));
      p.pose.row(3) +=
          Eigen::RowVector3d(gaussian(rng, 0.05), gaussian(rng, 0.08), gaussian(rng, 0.08));
      break;
    case Activity::kTurn: {  // torso twisted, one foot stepping round
      const double twist = uniformIn(rng, -0.5, 0.5);
      for (const int k : {3, 6, 9}) p.pose.row(k).y() += twist / 3;
      p.pose.row(1) += Eigen::RowVector3d(-uniformIn(rng, 0.1, 0.4), twist, 0.1);
      p.pose.row(4).x() += uniformIn(rng, 0.1, 0.5);
      break;
    }
    case Activity::kGesture:  // one or both arms raised or pointing
      for (const int side : {16, 17}) {
        if (side == 17 && uniformIn(rng, 0, 1) < 0.5) continue;
        const double s = side == 16 ? 1.0 : -1.0;
        p.pose.row(side) << gaussian(rng, 0.4), s * uniformIn(rng, -1.2, 0.4),
            s * uniformIn(rng, -1.3, 1.1);
        p.pose.row(side + 2) << 0, s * -uniformIn(rng, 0.0, 2.2), 0;
      }
      break;
    case Activity::kPhone:  // right hand at the ear
      p.pose.row(17) << gaussian(rng, 0.1), 0.35 + gaussian(rng, 0.1), 0.95 + gaussian(rng, 0.1);
      p.pose.row(19) << 0, 2.3 + gaussian(rng, 0.1), 0;
      p.pose.row(21) << gaussian(rng, 0.2), 0, gaussian(rng, 0.2);
      p.pose.row(15) << 0.15 + gaussian(rng, 0.05), gaussian(rng, 0.1), -0.1 + gaussian(rng, 0.05);
      break;
    case Activity::kCarry:  // a box held in front, or a bag at the side
      if (uniformIn(rng, 0, 1) < 0.5) {
        setLeftRight(p, 16, {0, -0.5 + gaussian(rng, 0.1), -1.0 + gaussian(rng, 0.1)});
        setLeftRight(p, 18, {0, -1.4 + gaussian(rng, 0.15), 0});
      } else {
        p.pose.row(16) << 0, gaussian(rng, 0.05), -1.45 + gaussian(rng, 0.05);
        p.pose.row(3).z() += 0.08;  // leaning away from the load
      }
      break;
    case Activity::kBend: {  // bending over
      const double bend = uniformIn(rng, 0.3, 1.0);
      for (const int k : {3, 6, 9}) p.pose.row(k).x() += bend * uniformIn(rng, 0.3, 0.6);
      const double hip = -bend * uniformIn(rng, 0.6, 1.3);
      setLeftRight(p, 1, {hip, 0, 0.05});
      setLeftRight(p, 4, {uniformIn(rng, 0.0, 0.5), 0, 0});
      setLeftRight(p, 16, {0, -bend * 0.8, -1.2});
      break;
    }
    case Activity::kSit: {  // on a chair, hands on the lap
      const double hip = -uniformIn(rng, 1.3, 1.7), knee = uniformIn(rng, 1.3, 1.8);
      setLeftRight(p, 1,
                   {hip + gaussian(rng, 0.08), gaussian(rng, 0.1), 0.1 + gaussian(rng, 0.05)});
      setLeftRight(p, 4, {knee + gaussian(rng, 0.08), 0, 0});
      setLeftRight(p, 16, {0, -0.45 + gaussian(rng, 0.1), -1.15 + gaussian(rng, 0.1)});
      setLeftRight(p, 18, {0, -0.9 + gaussian(rng, 0.15), 0});
      p.pose.row(3).x() += gaussian(rng, 0.1);
      break;
    }
  }
  applyJointLimits(p);
  return p;
}

PoseSample PoseSampler::sample(std::mt19937_64& rng) const {
  PoseSample s;
  const bool held_out = options_.clips == ClipSplit::kVal || options_.clips == ClipSplit::kTest ||
                        options_.clips == ClipSplit::kHeldOut;
  const double fraction = held_out ? options_.held_out_clip_fraction : options_.clip_fraction;
  if (!clips_.empty() && uniformIn(rng, 0, 1) < fraction) {
    const PoseClip& clip =
        library_->clips()[clips_[static_cast<std::size_t>(rng() % clips_.size())]];
    const std::size_t f = static_cast<std::size_t>(rng() % clip.frames.size());
    s.params.pose = clip.frames[f].pose;
    s.params.pose.row(0) = clip.frames[f].pose.row(0);
    s.activity = Activity::kClip;
    s.source = fmt::format("{}:{}", clip.name, f);
  } else {
    s.activity = kinds_[static_cast<std::size_t>(rng() % kinds_.size())];
    s.params = procedural(s.activity, rng);
    s.source = activityName(s.activity);
  }
  if (uniformIn(rng, 0, 1) < options_.mirror_probability) s.params = mirrorParams(s.params);
  s.params.transl.setZero();
  s.params.betas.resize(num_betas_);
  for (int k = 0; k < num_betas_; ++k) s.params.betas[k] = gaussian(rng, options_.shape_sigma);
  return s;
}

}  // namespace hmr
