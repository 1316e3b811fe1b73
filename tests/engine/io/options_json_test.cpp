// Option structs as JSON (hmr/io/json_file.h's JsonFields) and their Check() messages: every
// struct round-trips, unknown keys and wrong types are refused naming the key, and Check() names
// the field and its valid range.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>

#include "hmr/body/openbody.h"
#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/scene/batch.h"
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/sensor.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/mesh_ik.h"
#include "test_util.h"

namespace hmr {
namespace {

using nlohmann::json;

// Every key of `a` (recursively) holds another value in `b`: the test changed every field.
void expectEveryKeyChanged(const json& a, const json& b, const std::string& path = "") {
  for (const auto& item : a.items()) {
    const std::string key = path + item.key();
    ASSERT_TRUE(b.contains(item.key())) << key;
    if (item.value().is_object()) {
      expectEveryKeyChanged(item.value(), b.at(item.key()), key + ".");
    } else {
      EXPECT_NE(item.value(), b.at(item.key())) << "the test leaves '" << key << "' at its default";
    }
  }
}

// `changed` through JSON text and back equals itself; every field differs from the defaults.
template <class T, class Read>
void expectRoundTrip(const T& changed, Read read) {
  const json j = toJson(changed);
  expectEveryKeyChanged(toJson(T{}), j);
  const T back = read(json::parse(j.dump()), "options.json");
  EXPECT_TRUE(back == changed) << j.dump();
}

LocalizeOptions changedLocalize() {
  LocalizeOptions o;
  o.ground_cell_m = 3;
  o.ground_band_m = 0.2;
  o.cluster_tolerance_m = 0.4;
  o.min_cluster_points = 9;
  o.max_range_m = 70;
  o.merge_gap_m = 0.3;
  o.min_top_m = 0.6;
  o.max_top_m = 2.4;
  o.max_bottom_m = 1.5;
  o.min_extent_m = 0.3;
  o.max_length_m = 1.6;
  o.max_width_m = 1.2;
  o.min_width_m = 0.05;
  o.min_flatness = 0.2;
  o.reject_fov_truncated = false;
  o.fov_margin_deg = 0.5;
  o.truncated_min_length_m = 0.4;
  o.truncated_max_top_m = 0.6;
  o.crop_margin_m = 0.3;
  o.cube_crop = true;
  o.split_pairs = true;
  o.foot_height_m = 0.05;
  return o;
}

FitOptions changedFit() {
  FitOptions o;
  o.keypoint_sigma_m = 0.03;
  o.point_sigma_m = 0.04;
  o.point_robust_m = 0.06;
  o.pose_prior_weight = 0.5;
  o.shape_weight = 1.5;
  o.limit_weight = 20;
  o.max_points = 400;
  o.rounds = 3;
  o.iterations_per_round = 20;
  return o;
}

PipelineOptions changedPipeline() {
  PipelineOptions o;
  o.localize = changedLocalize();
  o.finder = PersonFinder::kSeeds;
  o.seeds = {{1.5, -2.25, 0.125}, {3, 4, 5.1}};
  o.fit = changedFit();
  o.heading_starts = 2;
  o.engine_points = 512;
  o.min_points = 5;
  o.use_keypoints = false;
  o.engine = PersonEngine::kLidarHmrFit;
  o.network_joint_sigma_m = 0.08;
  o.min_person_score = 0.4;
  o.min_person_points = 7;
  return o;
}

TrackOptions changedTrack() {
  TrackOptions o;
  o.enabled = false;
  o.frame_time_s = 0.05;
  o.gate_m = 2;
  o.acceleration_sigma = 3;
  o.measurement_sigma_m = 0.2;
  o.height_weight = 0.5;
  o.max_misses = 4;
  o.shape = true;
  o.temporal = true;
  o.pose_smoothing = 2;
  o.pose_order = 2;
  o.path_smoothing = 2;
  o.walking_speed = 0.8;
  o.fit_joint_weight = 0.5;
  return o;
}

BatchOptions changedBatch() {
  BatchOptions o;
  o.pipeline = changedPipeline();
  o.read.max_points = 1000;
  o.shard = 1;
  o.shards = 3;
  o.shard_by = "sequence";
  o.resume = false;
  o.eval_min_points = 20;
  o.eval_max_distance_m = 25;
  o.track = changedTrack();
  return o;
}

PersonSynthOptions changedPersonSynth() {
  PersonSynthOptions o;
  o.min_distance_m = 6;
  o.max_distance_m = 20;
  o.occluder_probability = 0.5;
  o.min_points = 3;
  o.noise = false;
  return o;
}

TEST(OptionsJson, EveryStructRoundTrips) {
  expectRoundTrip(changedLocalize(), localizeOptionsFromJson);
  expectRoundTrip(changedFit(), fitOptionsFromJson);
  expectRoundTrip(changedPipeline(), pipelineOptionsFromJson);
  expectRoundTrip(changedBatch(), batchOptionsFromJson);
  expectRoundTrip(changedTrack(), trackOptionsFromJson);
  ReadOptions read;
  read.max_points = 12345;
  expectRoundTrip(read, readOptionsFromJson);

  MeshIkOptions ik;
  ik.weight_threshold = 0.8;
  ik.min_vertices = 10;
  ik.pose_sweeps = 2;
  ik.shape_rounds = 2;
  ik.polish_iterations = 4;
  ik.polish_vertices_per_joint = 7;
  ik.shape_ridge = 1e-5;
  ik.vertex_sigma_m = 0.08;
  ik.joint_sigma_m = 0.02;
  ik.polish_shape_weight = 0.5;
  ik.polish_pose_weight = 2;
  expectRoundTrip(ik, meshIkOptionsFromJson);

  expectRoundTrip(changedPersonSynth(), personSynthOptionsFromJson);
  PersonDatasetOptions dataset;
  dataset.person = changedPersonSynth();
  dataset.count = 50;
  dataset.seed = std::numeric_limits<std::uint64_t>::max();  // beyond 2^53: exact
  dataset.val_fraction = 0.2;
  dataset.shard_size = 10;
  dataset.vertices = true;
  expectRoundTrip(dataset, personDatasetOptionsFromJson);

  SceneSynthOptions scene;
  scene.persons = 6;
  scene.frames = 2;
  scene.seed = 7;
  scene.min_distance_m = 5;
  scene.max_distance_m = 25;
  scene.noise = false;
  scene.clutter = SceneClutter::kBoxes;
  scene.crossings = 1;
  scene.groups = 1;
  scene.idle_motion = true;
  expectRoundTrip(scene, sceneSynthOptionsFromJson);

  OpenBodyOptions body;
  body.assets_dir = "assets/makehuman";
  body.target_vertices = 3000;
  body.shape_samples = 50;
  body.seed = 7;
  const OpenBodyOptions body_back =
      openBodyOptionsFromJson(json::parse(toJson(body).dump()), "body.json");
  EXPECT_TRUE(body_back == body);

  SensorModel sensor = builtinSensor("vlp16");
  sensor.name = "mine";
  sensor.mount_pitch_deg = 1.5;
  EXPECT_TRUE(sensorFromJson(json::parse(sensorToJson(sensor).dump()), "s.json") == sensor);
}

TEST(OptionsJson, ReadingStartsFromTheDefaultsAndTakesTheKeysPresent) {
  const FitOptions f = fitOptionsFromJson({{"rounds", 2}}, "fit.json");
  FitOptions expected;
  expected.rounds = 2;
  EXPECT_TRUE(f == expected);
  const BatchOptions b = batchOptionsFromJson(
      {{"pipeline", {{"fit", {{"max_points", 7}}}, {"finder", "boxes"}}}}, "run.json");
  EXPECT_EQ(b.pipeline.fit.max_points, 7);
  EXPECT_EQ(b.pipeline.fit.rounds, FitOptions{}.rounds);
  EXPECT_EQ(b.pipeline.finder, PersonFinder::kBoxes);
  EXPECT_EQ(b.pipeline.heading_starts, PipelineOptions{}.heading_starts);
  EXPECT_TRUE(pipelineOptionsFromJson(json::object(), "p.json") == PipelineOptions{});
}

TEST(OptionsJson, UnknownKeysAreNamedWithTheValidOnes) {
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson({{"keypoint_sigma", 0.1}}, "fit.json"), InputError,
                        "fit.json: unknown key 'keypoint_sigma' (valid keys: keypoint_sigma_m, "
                        "point_sigma_m, point_robust_m, pose_prior_weight, shape_weight, "
                        "limit_weight, max_points, rounds, iterations_per_round)");
  HMR_EXPECT_THROW_WITH(batchOptionsFromJson({{"pipeline", {{"fit", {{"sigma", 1}}}}}}, "run.json"),
                        InputError,
                        "run.json: unknown key 'pipeline.fit.sigma' (valid keys in 'pipeline.fit': "
                        "keypoint_sigma_m, point_sigma_m,");
  // Threads are the executor's, not an option.
  HMR_EXPECT_THROW_WITH(pipelineOptionsFromJson({{"threads", 2}}, "p.json"), InputError,
                        "p.json: unknown key 'threads' (valid keys: localize, finder, seeds, fit, "
                        "heading_starts, engine_points, min_points, use_keypoints, engine, "
                        "network_joint_sigma_m, min_person_score, min_person_points)");
  HMR_EXPECT_THROW_WITH(sceneSynthOptionsFromJson({{"threads", 2}}, "s.json"), InputError,
                        "unknown key 'threads'");
  HMR_EXPECT_THROW_WITH(meshIkOptionsFromJson({{"threads", 2}}, "ik.json"), InputError,
                        "unknown key 'threads'");
  HMR_EXPECT_THROW_WITH(
      personDatasetOptionsFromJson({{"person", {{"occluders", 0.1}}}}, "d.json"), InputError,
      "d.json: unknown key 'person.occluders' (valid keys in 'person': min_distance_m, "
      "max_distance_m, occluder_probability, min_points, noise)");
  HMR_EXPECT_THROW_WITH(
      sensorFromJson({{"elevations_deg", {0, -1}}, {"range_noise_sigma_m", 0.1}}, "s.json"),
      InputError,
      "s.json: unknown key 'range_noise_sigma_m' (valid keys: name, "
      "elevations_deg, beams, azimuth_step_deg,");
}

TEST(OptionsJson, WrongTypesNameTheField) {
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson({{"rounds", "four"}}, "fit.json"), InputError,
                        "fit.json: key 'rounds' must be an integer, found string");
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson({{"rounds", 2.5}}, "fit.json"), InputError,
                        "fit.json: key 'rounds' must be an integer, found 2.5");
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson({{"rounds", 1e300}}, "fit.json"), InputError,
                        "fit.json: key 'rounds' = 1e+300 lies outside");
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson({{"keypoint_sigma_m", "x"}}, "fit.json"), InputError,
                        "fit.json: key 'keypoint_sigma_m' must be a number, found string");
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson(json::array(), "fit.json"), InputError,
                        "fit.json: expected a JSON object, found array");
  HMR_EXPECT_THROW_WITH(pipelineOptionsFromJson({{"use_keypoints", 1}}, "p.json"), InputError,
                        "p.json: key 'use_keypoints' must be true or false, found number");
  HMR_EXPECT_THROW_WITH(pipelineOptionsFromJson({{"finder", "voxels"}}, "p.json"), InputError,
                        "p.json: key 'finder' must be one of clusters, boxes, seeds, found "
                        "'voxels'");
  HMR_EXPECT_THROW_WITH(pipelineOptionsFromJson({{"localize", 3}}, "p.json"), InputError,
                        "p.json: key 'localize' must be a JSON object, found number");
  HMR_EXPECT_THROW_WITH(pipelineOptionsFromJson({{"seeds", {{1, 2}}}}, "p.json"), InputError,
                        "p.json: key 'seeds' must be a list of [x, y, z] points");
  HMR_EXPECT_THROW_WITH(
      batchOptionsFromJson({{"pipeline", {{"localize", {{"cube_crop", "yes"}}}}}}, "run.json"),
      InputError,
      "run.json: key 'pipeline.localize.cube_crop' must be true or false, found string");
  HMR_EXPECT_THROW_WITH(batchOptionsFromJson({{"read", {{"max_points", -1}}}}, "run.json"),
                        InputError, "run.json: key 'read.max_points' = -1 lies outside [0,");
  HMR_EXPECT_THROW_WITH(openBodyOptionsFromJson({{"assets_dir", 1}}, "b.json"), InputError,
                        "b.json: key 'assets_dir' must be a string, found number");
  HMR_EXPECT_THROW_WITH(sensorFromJson({{"elevations_deg", {0}}, {"dropout", "none"}}, "s.json"),
                        InputError, "s.json: key 'dropout' must be a number, found string");
}

TEST(OptionsJson, ValuesReadAreChecked) {
  HMR_EXPECT_THROW_WITH(fitOptionsFromJson({{"keypoint_sigma_m", -1}}, "fit.json"), InputError,
                        "fit.json: keypoint_sigma_m must be > 0 (got -1)");
  HMR_EXPECT_THROW_WITH(
      batchOptionsFromJson({{"pipeline", {{"fit", {{"keypoint_sigma_m", -1}}}}}}, "run.json"),
      InputError, "run.json: pipeline.fit.keypoint_sigma_m must be > 0 (got -1)");
  HMR_EXPECT_THROW_WITH(pipelineOptionsFromJson({{"finder", "seeds"}}, "p.json"), InputError,
                        "p.json: seeds must hold at least one point for finder 'seeds' (got 0)");
}

TEST(OptionsCheck, DefaultsAreValid) {
  EXPECT_EQ(LocalizeOptions{}.Check(), "");
  EXPECT_EQ(FitOptions{}.Check(), "");
  EXPECT_EQ(PipelineOptions{}.Check(), "");
  EXPECT_EQ(BatchOptions{}.Check(), "");
  EXPECT_EQ(ReadOptions{}.Check(), "");
  EXPECT_EQ(MeshIkOptions{}.Check(), "");
  EXPECT_EQ(PersonSynthOptions{}.Check(), "");
  EXPECT_EQ(PersonDatasetOptions{}.Check(), "");
  EXPECT_EQ(SceneSynthOptions{}.Check(), "");
  OpenBodyOptions body;
  EXPECT_EQ(body.Check(), "assets_dir must name the MakeHuman asset folder (got '')");
  body.assets_dir = "makehuman";
  EXPECT_EQ(body.Check(), "");
  for (const auto& name : builtinSensorNames()) EXPECT_EQ(builtinSensor(name).Check(), "");
}

TEST(OptionsCheck, InvalidValuesNameTheFieldAndTheRange) {
  FitOptions fit;
  fit.keypoint_sigma_m = -1;
  EXPECT_EQ(fit.Check(), "keypoint_sigma_m must be > 0 (got -1)");
  fit = {};
  fit.point_sigma_m = std::nan("");
  EXPECT_EQ(fit.Check(), "point_sigma_m must be > 0 (got nan)");

  PipelineOptions pipeline;
  pipeline.fit.keypoint_sigma_m = -1;
  EXPECT_EQ(pipeline.Check(), "fit.keypoint_sigma_m must be > 0 (got -1)");
  pipeline = {};
  pipeline.localize.ground_cell_m = 0.1;
  EXPECT_EQ(pipeline.Check(), "localize.ground_cell_m must lie in [0.5, 20] (got 0.1)");
  pipeline = {};
  pipeline.heading_starts = 0;
  EXPECT_EQ(pipeline.Check(), "heading_starts must lie in [1, 16] (got 0)");

  BatchOptions batch;
  batch.pipeline.fit.rounds = 0;
  EXPECT_EQ(batch.Check(), "pipeline.fit.rounds must be >= 1 (got 0)");
  batch = {};
  batch.read.max_points = 0;
  EXPECT_EQ(batch.Check(), "read.max_points must be >= 1 (got 0)");
  batch = {};
  batch.shard = 2;
  batch.shards = 2;
  EXPECT_EQ(batch.Check(), "shard must lie in [0, shards) with shards = 2 (got 2)");

  LocalizeOptions localize;
  localize.max_top_m = 0.5;
  EXPECT_EQ(localize.Check(), "max_top_m must be >= min_top_m = 0.7 (got 0.5)");

  MeshIkOptions ik;
  ik.min_vertices = 2;
  EXPECT_EQ(ik.Check(), "min_vertices must be >= 3 (got 2)");

  PersonDatasetOptions dataset;
  dataset.person.occluder_probability = 2;
  EXPECT_EQ(dataset.Check(), "person.occluder_probability must lie in [0, 1] (got 2)");

  SceneSynthOptions scene;
  scene.frames = 0;
  EXPECT_EQ(scene.Check(), "frames must lie in [1, 100000] (got 0)");

  SensorModel sensor = builtinSensor("vlp16");
  sensor.dropout_far = 2;
  EXPECT_EQ(sensor.Check(), "dropout_far must lie in [0, 1] (got 2)");
  sensor.elevation_deg[3] = 95;
  EXPECT_EQ(sensor.Check(), "elevations_deg[3] must lie in [-89, 89] (got 95)");
}

TEST(OptionsCheck, RequireValidThrowsTheProblem) {
  EXPECT_NO_THROW(requireValid("", "fit options"));
  HMR_EXPECT_THROW_WITH(requireValid("rounds must be >= 1 (got 0)", "fit options"), InputError,
                        "fit options: rounds must be >= 1 (got 0)");
  FitOptions fit;
  fit.rounds = 0;
  HMR_EXPECT_THROW_WITH(requireValid(fit.Check()), InputError, "rounds must be >= 1 (got 0)");
}

}  // namespace
}  // namespace hmr
