#pragma once
// Synthetic training and test data: person crops and full LiDAR scenes.
//
// Person crops ("hmr-persons" dataset, version 1). A folder with `index.json` and shards
// `train/shard_NNNNN.npz`, `val/shard_NNNNN.npz`. index.json: {"format": "hmr-persons",
// "version": 1, "sensor": {sensor JSON}, "body_model": name, "seed", "count", "options": {...},
// "splits": {"train": [{"file", "count"}...], "val": [...]}}. Each shard holds N samples:
//   offsets (N+1) i8      points of sample i are rows offsets[i] .. offsets[i+1]-1
//   points (P, 3) f4      sensor frame (x forward, y left, z up), metres
//   centre (N, 3) f4      crop centre = bounding-box centre of the sample's points
//   global_orient (N, 3), body_pose (N, 69), betas (N, 10), transl (N, 3)  f8, sensor frame
//   joints (N, 24, 3) f4  SMPL-order joints, sensor frame
//   vertices (N, V, 3) f4 optional (--vertices)
//   distance (N) f4, occlusion (N) f4 (share of the person's returns hidden by occluders),
//   activity (N) u1 (Activity enum), index (N) i8 (sample number, the per-sample seed input)
// Person-centred points are points - centre. Sample i is drawn from seed mix(seed, i) alone,
// so datasets are reproducible byte for byte and any shard can be regenerated on its own.
//
// Scenes: frame_NNNNNN.pcd (x y z intensity label; label 0 = background, k = person k) and
// frame_NNNNNN.gt.json: {"frame", "sensor", "persons": [{"id", "box": {"center", "size",
// "yaw"}, "num_points", "distance", "activity", "global_orient", "body_pose", "betas",
// "transl", "joints"}]}, all in the sensor frame.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/core/control.h"
#include "hmr/sim/pose_sampler.h"
#include "hmr/sim/sensor.h"

namespace hmr {

template <class T>
class JsonFields;  // hmr/io/json_file.h

struct PersonSynthOptions {
  double min_distance_m = 5;
  double max_distance_m = 25;
  double occluder_probability = 0.3;
  int min_points = 1;  // redraw (deterministically) samples with fewer returns
  bool noise = true;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const PersonSynthOptions&) const = default;
};

struct PersonSample {
  std::vector<Eigen::Vector3f> points;  // sensor frame
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();
  BodyParams params;      // sensor frame
  JointPositions joints;  // sensor frame
  Points3 vertices;       // sensor frame
  double distance = 0;
  double occlusion = 0;
  Activity activity = Activity::kStand;
  std::string source;
};

// One person crop from `seed`. Deterministic.
PersonSample synthesizePerson(const BodyModel& model, const PoseSampler& sampler,
                              const SensorModel& sensor, const PersonSynthOptions& options,
                              std::uint64_t seed);

struct PersonDatasetOptions {
  PersonSynthOptions person;
  int count = 1000;
  std::uint64_t seed = 1;
  double val_fraction = 0.1;
  int shard_size = 1000;
  bool vertices = false;
  std::string Check() const;
  bool operator==(const PersonDatasetOptions&) const = default;
};

struct DatasetSummary {
  int train = 0, val = 0;
  double seconds = 0;
  std::vector<int> points_per_sample;
  // kCancelled: generation stopped early; the folder holds a complete, smaller dataset
  // (index.json's count says how many samples).
  Termination termination = Termination::kConverged;
};

// Samples in parallel on control's pool (the output does not depend on the thread count);
// progress counts samples.
DatasetSummary writePersonDataset(const std::filesystem::path& dir, const BodyModel& model,
                                  const PoseSampler& sampler, const SensorModel& sensor,
                                  const PersonDatasetOptions& options, const Control& control = {});

// Reads a dataset written by writePersonDataset. Throws hmr::InputError naming the file.
class PersonDataset {
 public:
  static PersonDataset open(const std::filesystem::path& dir);
  PersonDataset(PersonDataset&&) noexcept;
  PersonDataset& operator=(PersonDataset&&) noexcept;
  ~PersonDataset();
  std::size_t size(const std::string& split) const;
  PersonSample get(const std::string& split, std::size_t i) const;  // without `source`
  const SensorModel& sensor() const;

 private:
  PersonDataset();
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// What stands in a scene beside its people: nothing; the boxes of the first scenes (cars, poles,
// walls); or a street (trees, bushes, hedges, sign and lamp posts, bicycles, benches, bollards,
// fences, facades with windows and doors, shaped cars).
enum class SceneClutter { kNone, kBoxes, kStreet };

struct SceneSynthOptions {
  int persons = 5;
  int frames = 1;
  std::uint64_t seed = 1;
  double min_distance_m = 4;
  double max_distance_m = 30;
  bool noise = true;
  SceneClutter clutter = SceneClutter::kStreet;
  // Sequences worth tracking (all off by default, so earlier seeds give the same scenes):
  // `crossings` pairs of walkers whose paths cross mid-sequence (one passing behind the other
  // as the sensor sees them; many start or end out of range, so people enter and leave),
  // `groups` pairs walking side by side 0.7-0.9 m apart, and `idle_motion`: standing people
  // sway, turn slowly and gesture instead of holding a frozen pose. Crossing and group walkers
  // are among the `persons` (2 each).
  int crossings = 0;
  int groups = 0;
  bool idle_motion = false;
  std::string Check() const;
  bool operator==(const SceneSynthOptions&) const = default;
};

// The options as JSON, every field by its name (the person options nested as "person");
// reading starts from the defaults, takes the keys present and checks the result
// (hmr::InputError naming `what` and the key; unknown keys are refused).
nlohmann::json toJson(const PersonSynthOptions& options);
PersonSynthOptions personSynthOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<PersonSynthOptions>& personSynthOptionsFields();
nlohmann::json toJson(const PersonDatasetOptions& options);
PersonDatasetOptions personDatasetOptionsFromJson(const nlohmann::json& json,
                                                  const std::string& what);
const JsonFields<PersonDatasetOptions>& personDatasetOptionsFields();
nlohmann::json toJson(const SceneSynthOptions& options);
SceneSynthOptions sceneSynthOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<SceneSynthOptions>& sceneSynthOptionsFields();

struct SceneSummary {
  int frames = 0;
  std::vector<int> person_points;  // per frame and person
  double seconds = 0;
  // kCancelled: stopped early; the folder holds the frames written (scene.json says how many).
  Termination termination = Termination::kConverged;
};

SceneSummary writeScene(const std::filesystem::path& dir, const BodyModel& model,
                        const MotionLibrary* motions, const SensorModel& sensor,
                        const SceneSynthOptions& options, const Control& control = {});

}  // namespace hmr
