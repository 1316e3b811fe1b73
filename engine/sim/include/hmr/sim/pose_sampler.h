#pragma once
// Poses and shapes for synthetic people.
//
// A MotionLibrary holds motion clips retargeted to the body model (any folder of BVH files).
// The PoseSampler draws, per person: an activity (a motion-clip frame, or a procedural pose:
// standing, idle sway, turning, arm gesture, phone at the ear, carrying, bending, sitting),
// optional left/right mirroring, betas ~ N(0, I). Procedural poses respect per-joint limits
// (clamped axis-angle components, SMPL local frames). Heading and position are the caller's.
#include <cstdint>
#include <filesystem>
#include <random>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/body/joint_limits.h"
#include "hmr/core/progress.h"
#include "hmr/sim/bvh.h"

namespace hmr {

class MotionLibrary {
 public:
  // Reads and retargets every *.bvh under `dir` (sorted by path). Throws hmr::InputError if the
  // folder is missing or holds no usable clip; a clip that fails is skipped with a warning on
  // hmr::logger().
  static MotionLibrary load(const std::filesystem::path& dir, const BodyModel& model,
                            const ProgressCallback& progress = {});
  void add(PoseClip clip) { clips_.push_back(std::move(clip)); }
  const std::vector<PoseClip>& clips() const { return clips_; }
  std::size_t totalFrames() const;

 private:
  std::vector<PoseClip> clips_;
};

enum class Activity { kClip, kStand, kIdle, kTurn, kGesture, kPhone, kCarry, kBend, kSit };
const char* activityName(Activity a);

struct PoseSample {
  BodyParams params;  // pose and betas; transl zero; model frame
  Activity activity = Activity::kStand;
  std::string source;  // clip name and frame, or the activity
};

// Which of the library's clips a sampler draws from. The held-out clips are every fifth clip in
// the library's (sorted) order, starting with the third: index % 5 == 2. Training uses the
// others, so a validation or evaluation set drawn from the held-out clips has poses the network
// never saw. A split with no clip (a library of one or two clips) gives procedural poses only.
enum class ClipSplit { kAll, kTrain, kHeldOut };
const char* clipSplitName(ClipSplit s);
ClipSplit parseClipSplit(const std::string& text,
                         const std::string& what);  // InputError if unknown
bool clipInSplit(std::size_t index, ClipSplit s);

struct PoseSamplerOptions {
  double clip_fraction = 0.6;  // share of motion-clip poses (when the split has clips)
  ClipSplit clips = ClipSplit::kAll;
  double mirror_probability = 0.5;
  double shape_sigma = 1.0;  // betas ~ N(0, sigma^2)
};

class PoseSampler {
 public:
  PoseSampler(const MotionLibrary* library, int num_betas, PoseSamplerOptions options = {});
  PoseSample sample(std::mt19937_64& rng) const;
  // A procedural pose for one activity (no mirroring, zero shape).
  BodyParams procedural(Activity activity, std::mt19937_64& rng) const;

 private:
  const MotionLibrary* library_;
  std::vector<std::size_t> clips_;  // indices of the split's clips
  int num_betas_;
  PoseSamplerOptions options_;
};

}  // namespace hmr
