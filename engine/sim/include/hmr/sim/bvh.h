#pragma once
// BVH motion files (Biovision hierarchy) and their retargeting to the body model.
//
// Reading: HIERARCHY (ROOT / JOINT / End Site with OFFSET and CHANNELS) then MOTION (Frames,
// Frame Time, one line of channel values per frame). Rotation channels compose in the listed
// order: "Zrotation Yrotation Xrotation" means R = Rz Ry Rx; a child's position is
// parent position + parent global rotation * OFFSET. Angles in degrees.
// Errors throw hmr::InputError naming the file and line.
#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"

namespace hmr {

enum class BvhChannel { kXpos, kYpos, kZpos, kXrot, kYrot, kZrot };

struct BvhJoint {
  std::string name;
  int parent = -1;
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  std::vector<BvhChannel> channels;
  int first_channel = 0;  // column of its first channel in `frames`
};

struct BvhMotion {
  std::string name;
  std::vector<BvhJoint> joints;  // parents before children; End Sites are not joints
  double frame_time = 1.0 / 30;
  Eigen::MatrixXd frames;  // frames x channels

  int numFrames() const { return static_cast<int>(frames.rows()); }
  int find(const std::string& joint) const;  // -1 if absent
  // Global rotations and positions of every joint at `frame` (-1: the rest pose, all zero).
  void pose(int frame, std::vector<Eigen::Matrix3d>& rotation,
            std::vector<Eigen::Vector3d>& position) const;
};

BvhMotion parseBvh(const std::string& text, const std::string& what);
BvhMotion readBvh(const std::filesystem::path& path);

// A clip as body-model poses: per frame the 24 local rotations (SMPL order, model frame) and in
// `transl` the root trajectory (metres, model frame, relative to the first frame).
struct PoseClip {
  std::string name;
  std::string activity;  // what the clip shows ("walk", "run/jog"): MotionLibrary::load
  double fps = 30;
  std::vector<BodyParams> frames;
};

// Retargets BVH skeletons whose joint names follow the CMU MotionBuilder convention (Hips,
// LeftUpLeg, ...) or MakeHuman's default skeleton (Root, UpLeg_L, ...) onto a body model:
// global joint rotations are transferred with a per-bone rest-direction correction (the BVH
// rest pose need not be a T-pose), axes are found from the rest skeleton (up: hips to head,
// forward: ankle to toe), and lengths are scaled by the leg-length ratio.
// Throws hmr::InputError listing the skeleton conventions it knows when names do not match.
PoseClip retargetBvh(const BvhMotion& motion, const BodyModel& model);

}  // namespace hmr
