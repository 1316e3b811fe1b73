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

// Which poses a sampler draws: the splits hold out whole subjects and whole kinds of activity,
// so the network is tested on people and motions it never trained on.
// - test (chooses nothing; the figures of docs/accuracy.md): CMU subject 09 (runs, a walk), every
//   clip whose activity is a run or a dance, and the procedural "carry" poses;
// - val (training's validation curve and the settings chosen on it): CMU subject 03 (walks on
//   uneven terrain) and the procedural "phone" poses;
// - train: the rest (walks, a bend, MakeHuman's walks; stand, idle, turn, gesture, bend, sit).
// A clip's subject is the part of its name before '_' (CMU's "09_05"), else its name; its
// activity is INDEX.tsv's, else its name without digits. A library without such clips (a user's
// own folder) is all train: val and test then hold procedural poses only. held-out = val + test.
// The earlier split, which the weights shipped before train_wild.json were trained against, stays
// for their figures: fifth-held-out is every fifth clip in the library's sorted order (index %
// 5 == 2), fifth-train the others, both with every procedural activity.
enum class ClipSplit { kAll, kTrain, kVal, kTest, kHeldOut, kFifthTrain, kFifthHeldOut };
const char* clipSplitName(ClipSplit s);
ClipSplit parseClipSplit(const std::string& text,
                         const std::string& what);  // InputError if unknown
ClipSplit splitOfClip(const PoseClip& clip);        // kTrain, kVal or kTest
ClipSplit splitOfActivity(Activity a);              // procedural kinds: kTrain, kVal or kTest
bool inSplit(ClipSplit of, ClipSplit split);        // `of` (train, val or test) belongs to `split`

struct PoseSamplerOptions {
  double clip_fraction = 0.6;           // share of motion-clip poses (when the split has clips)
  double held_out_clip_fraction = 0.8;  // the same for val, test and held-out (one kind each)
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
  std::vector<Activity> kinds_;     // the split's procedural activities
  int num_betas_;
  PoseSamplerOptions options_;
};

}  // namespace hmr
