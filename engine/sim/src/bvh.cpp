#include "hmr/sim/bvh.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <charconv>
#include <cmath>
#include <fstream>
#include <map>
#include <numbers>
#include <sstream>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"

namespace hmr {

namespace {

class Tokens {
 public:
  Tokens(const std::string& text, std::string what) : what_(std::move(what)) {
    std::size_t line = 1, i = 0;
    while (i < text.size()) {
      const char c = text[i];
      if (c == '\n') {
        ++line;
        ++i;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++i;
      } else {
        const std::size_t start = i;
        while (i < text.size() && !std::isspace(static_cast<unsigned char>(text[i]))) ++i;
        tokens_.emplace_back(text.substr(start, i - start), line);
      }
    }
  }
  bool done() const { return pos_ >= tokens_.size(); }
  const std::string& peek() const {
    if (done()) fail("unexpected end of file");
    return tokens_[pos_].first;
  }
  std::string next() {
    const std::string& t = peek();
    ++pos_;
    return t;
  }
  void expect(const std::string& word) {
    const std::string got = next();
    if (got != word) failAt(pos_ - 1, fmt::format("expected '{}', found '{}'", word, got));
  }
  double number() {
    const std::string t = next();
    double v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size() || !std::isfinite(v))
      failAt(pos_ - 1, fmt::format("expected a number, found '{}'", t));
    return v;
  }
  long integer() {
    const std::string t = next();
    long v = 0;
    const auto [ptr, ec] = std::from_chars(t.data(), t.data() + t.size(), v);
    if (ec != std::errc() || ptr != t.data() + t.size())
      failAt(pos_ - 1, fmt::format("expected an integer, found '{}'", t));
    return v;
  }
  [[noreturn]] void fail(const std::string& why) const {
    throw InputError(
        fmt::format("{}:{}: {}", what_, tokens_.empty() ? 0 : tokens_.back().second, why));
  }
  [[noreturn]] void failAt(std::size_t index, const std::string& why) const {
    throw InputError(fmt::format("{}:{}: {}", what_, tokens_[index].second, why));
  }
  std::size_t position() const { return pos_; }

 private:
  std::string what_;
  std::vector<std::pair<std::string, std::size_t>> tokens_;
  std::size_t pos_ = 0;
};

BvhChannel parseChannel(Tokens& t) {
  const std::size_t at = t.position();
  const std::string c = t.next();
  if (c == "Xposition") return BvhChannel::kXpos;
  if (c == "Yposition") return BvhChannel::kYpos;
  if (c == "Zposition") return BvhChannel::kZpos;
  if (c == "Xrotation") return BvhChannel::kXrot;
  if (c == "Yrotation") return BvhChannel::kYrot;
  if (c == "Zrotation") return BvhChannel::kZrot;
  t.failAt(at, fmt::format("unknown channel '{}' (X/Y/Z position or rotation)", c));
}

void parseJoint(Tokens& t, BvhMotion& m, int parent, int& channels, int depth) {
  if (depth > 256) t.fail("hierarchy nested too deeply");
  BvhJoint j;
  j.name = t.next();
  j.parent = parent;
  t.expect("{");
  t.expect("OFFSET");
  for (int k = 0; k < 3; ++k) j.offset[k] = t.number();
  if (t.peek() == "CHANNELS") {
    t.next();
    const long n = t.integer();
    if (n < 0 || n > 6) t.fail(fmt::format("joint '{}' declares {} channels (0 to 6)", j.name, n));
    for (long k = 0; k < n; ++k) j.channels.push_back(parseChannel(t));
  }
  j.first_channel = channels;
  channels += static_cast<int>(j.channels.size());
  const int self = static_cast<int>(m.joints.size());
  m.joints.push_back(j);
  while (t.peek() != "}") {
    const std::string word = t.next();
    if (word == "JOINT") {
      parseJoint(t, m, self, channels, depth + 1);
    } else if (word == "End") {
      t.expect("Site");
      t.expect("{");
      t.expect("OFFSET");
      for (int k = 0; k < 3; ++k) t.number();
      t.expect("}");
    } else {
      t.failAt(
          t.position() - 1,
          fmt::format("expected JOINT, End Site or '}}' in joint '{}', found '{}'", j.name, word));
    }
  }
  t.expect("}");
}

Eigen::Matrix3d axisRotation(BvhChannel c, double degrees) {
  const double a = degrees * std::numbers::pi / 180.0;
  const Eigen::Vector3d axis = c == BvhChannel::kXrot   ? Eigen::Vector3d::UnitX()
                               : c == BvhChannel::kYrot ? Eigen::Vector3d::UnitY()
                                                        : Eigen::Vector3d::UnitZ();
  return Eigen::AngleAxisd(a, axis).toRotationMatrix();
}

// Source joint names for the 24 SMPL joints, per skeleton convention.
struct Convention {
  const char* name;
  std::array<const char*, kNumJoints> joints;
};
const std::array<Convention, 2> kConventions = {{
    {"CMU MotionBuilder (Hips, LeftUpLeg, ...)",
     {"Hips",        "LeftUpLeg",    "RightUpLeg",     "LowerBack",      "LeftLeg",
      "RightLeg",    "Spine",        "LeftFoot",       "RightFoot",      "Spine1",
      "LeftToeBase", "RightToeBase", "Neck1",          "LeftShoulder",   "RightShoulder",
      "Head",        "LeftArm",      "RightArm",       "LeftForeArm",    "RightForeArm",
      "LeftHand",    "RightHand",    "LeftFingerBase", "RightFingerBase"}},
    {"MakeHuman default (Root, UpLeg_L, ...)",
     {"Root",    "UpLeg_L",    "UpLeg_R",    "Spine1", "LoLeg_L",   "LoLeg_R",
      "Spine2",  "Foot_L",     "Foot_R",     "Spine3", "Toe_L",     "Toe_R",
      "Neck",    "Clavicle_L", "Clavicle_R", "Head",   "UpArm_L",   "UpArm_R",
      "LoArm_L", "LoArm_R",    "Hand_L",     "Hand_R", "Middle1_L", "Middle1_R"}},
}};

// The child whose direction defines each joint's bone (-1: leaf or root).
constexpr std::array<int, kNumJoints> kBoneChild = {-1, 4,  5,  6,  7,  8,  9,  10, 11, 12, -1, -1,
                                                    15, 16, 17, -1, 18, 19, 20, 21, 22, 23, -1, -1};

Eigen::Vector3d nearestAxis(const Eigen::Vector3d& v) {
  Eigen::Index k = 0;
  v.cwiseAbs().maxCoeff(&k);
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  a[k] = v[k] > 0 ? 1.0 : -1.0;
  return a;
}

}  // namespace

int BvhMotion::find(const std::string& joint) const {
  for (std::size_t i = 0; i < joints.size(); ++i) {
    if (joints[i].name == joint) return static_cast<int>(i);
  }
  return -1;
}

void BvhMotion::pose(int frame, std::vector<Eigen::Matrix3d>& rotation,
                     std::vector<Eigen::Vector3d>& position) const {
  rotation.assign(joints.size(), Eigen::Matrix3d::Identity());
  position.assign(joints.size(), Eigen::Vector3d::Zero());
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const BvhJoint& j = joints[i];
    Eigen::Matrix3d local = Eigen::Matrix3d::Identity();
    Eigen::Vector3d translation = Eigen::Vector3d::Zero();
    if (frame >= 0) {
      for (std::size_t c = 0; c < j.channels.size(); ++c) {
        const double v = frames(frame, j.first_channel + static_cast<int>(c));
        switch (j.channels[c]) {
          case BvhChannel::kXpos:
            translation.x() = v;
            break;
          case BvhChannel::kYpos:
            translation.y() = v;
            break;
          case BvhChannel::kZpos:
            translation.z() = v;
            break;
          default:
            local = local * axisRotation(j.channels[c], v);
        }
      }
    }
    if (j.parent < 0) {
      rotation[i] = local;
      position[i] = j.offset + translation;
    } else {
      const auto p = static_cast<std::size_t>(j.parent);
      rotation[i] = rotation[p] * local;
      position[i] = position[p] + rotation[p] * (j.offset + translation);
    }
  }
}

BvhMotion parseBvh(const std::string& text, const std::string& what) {
  Tokens t(text, what);
  BvhMotion m;
  m.name = std::filesystem::path(what).stem().string();
  if (t.done()) throw InputError(what + ": empty BVH file");
  t.expect("HIERARCHY");
  t.expect("ROOT");
  int channels = 0;
  parseJoint(t, m, -1, channels, 0);
  t.expect("MOTION");
  t.expect("Frames:");
  const long frames = t.integer();
  if (frames < 0 || frames > 10'000'000) t.fail(fmt::format("implausible frame count {}", frames));
  t.expect("Frame");
  t.expect("Time:");
  m.frame_time = t.number();
  if (!(m.frame_time > 0 && m.frame_time < 10))
    t.fail(fmt::format("frame time {} must lie in (0, 10) s", m.frame_time));
  m.frames.resize(frames, channels);
  for (long f = 0; f < frames; ++f) {
    for (int c = 0; c < channels; ++c) {
      if (t.done())
        t.fail(fmt::format("the file ends in frame {} of {} (each frame has {} values)", f, frames,
                           channels));
      m.frames(f, c) = t.number();
    }
  }
  if (!t.done()) t.failAt(t.position(), fmt::format("extra data after {} frames", frames));
  return m;
}

BvhMotion readBvh(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(fmt::format("{}: cannot open BVH file", path.string()));
  std::ostringstream ss;
  ss << in.rdbuf();
  return parseBvh(ss.str(), path.string());
}

PoseClip retargetBvh(const BvhMotion& motion, const BodyModel& model) {
  const Convention* convention = nullptr;
  std::array<int, kNumJoints> source{};
  for (const Convention& c : kConventions) {
    bool all = true;
    for (int k = 0; k < kNumJoints; ++k) {
      source[static_cast<std::size_t>(k)] = motion.find(c.joints[static_cast<std::size_t>(k)]);
      all = all && source[static_cast<std::size_t>(k)] >= 0;
    }
    if (all) {
      convention = &c;
      break;
    }
  }
  if (convention == nullptr) {
    std::string known;
    for (const Convention& c : kConventions)
      known += fmt::format("{}'{}'", known.empty() ? "" : ", ", c.name);
    throw InputError(
        fmt::format("{}: the skeleton's joint names match no known convention (known: {})",
                    motion.name, known));
  }
  std::vector<Eigen::Matrix3d> rest_rot, rot;
  std::vector<Eigen::Vector3d> rest_pos, pos;
  motion.pose(-1, rest_rot, rest_pos);
  auto src = [&](int k) { return static_cast<std::size_t>(source[static_cast<std::size_t>(k)]); };
  // Axes of the BVH world in the model frame (x left, y up, z forward).
  const Eigen::Vector3d up = nearestAxis(rest_pos[src(15)] - rest_pos[src(0)]);
  Eigen::Vector3d fwd = rest_pos[src(10)] - rest_pos[src(7)];
  fwd -= fwd.dot(up) * up;
  fwd = nearestAxis(fwd);
  Eigen::Matrix3d c;
  c.row(0) = up.cross(fwd).transpose();
  c.row(1) = up.transpose();
  c.row(2) = fwd.transpose();
  const JointPositions target = model.restJoints(Eigen::VectorXd::Zero(model.numBetas()));
  auto length = [](const Eigen::Vector3d& a, const Eigen::Vector3d& b) { return (a - b).norm(); };
  const double bvh_leg =
      length(rest_pos[src(1)], rest_pos[src(4)]) + length(rest_pos[src(4)], rest_pos[src(7)]);
  const double model_leg =
      (target.row(1) - target.row(4)).norm() + (target.row(4) - target.row(7)).norm();
  if (!(bvh_leg > 0)) throw InputError(motion.name + ": the BVH skeleton has zero-length legs");
  const double scale = model_leg / bvh_leg;
  // Per joint: the rotation taking the model's rest bone direction to the BVH's.
  std::array<Eigen::Matrix3d, kNumJoints> correction;
  for (int k = 0; k < kNumJoints; ++k) {
    const int child = kBoneChild[static_cast<std::size_t>(k)];
    const int parent = kSmplParents[static_cast<std::size_t>(k)];
    if (child < 0) {
      correction[static_cast<std::size_t>(k)] =
          parent < 0 ? Eigen::Matrix3d::Identity() : correction[static_cast<std::size_t>(parent)];
      continue;
    }
    const Eigen::Vector3d d_bvh = c * (rest_pos[src(child)] - rest_pos[src(k)]);
    const Eigen::Vector3d d_model = (target.row(child) - target.row(k)).transpose();
    correction[static_cast<std::size_t>(k)] =
        d_bvh.norm() > 1e-9 ? rotationBetween(d_model.normalized(), d_bvh.normalized())
                            : Eigen::Matrix3d::Identity();
  }
  PoseClip clip;
  clip.name = motion.name;
  clip.fps = 1.0 / motion.frame_time;
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  for (int f = 0; f < motion.numFrames(); ++f) {
    motion.pose(f, rot, pos);
    std::array<Eigen::Matrix3d, kNumJoints> global;
    BodyParams p;
    for (int k = 0; k < kNumJoints; ++k) {
      global[static_cast<std::size_t>(k)] =
          c * rot[src(k)] * c.transpose() * correction[static_cast<std::size_t>(k)];
    }
    const JointRotations local = localFromGlobal(kSmplParents, global);
    for (int k = 0; k < kNumJoints; ++k)
      p.pose.row(k) = matrixToAxisAngle(local[static_cast<std::size_t>(k)]).transpose();
    const Eigen::Vector3d root = scale * (c * pos[src(0)]);
    if (f == 0) start = root;
    p.transl = root - start;
    clip.frames.push_back(p);
  }
  return clip;
}

}  // namespace hmr
