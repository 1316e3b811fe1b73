#pragma once
// The per-frame pipeline: find the people in a frame, crop each, reconstruct its body, and the
// results as versioned JSON ("hmr-run-frame", version 1):
//   {"format": "hmr-run-frame", "version": 1, "id", "source", "reader", "points",
//    "dropped_non_finite", "ground_points", "finder": "clusters" | "boxes" | "seeds" | "segmented",
//    "body_model", "timings_ms": {"read", "localize", "reconstruct", "total"},
//    "persons": [{"id", "box": {"center", "size", "yaw"}, "num_points", "distance",
//                 "joints": [[x, y, z] x 24] (SMPL order, sensor frame),
//                 "global_orient", "body_pose", "betas", "transl" (smplx keys, sensor frame),
//                 "engine": "smplify-cloud" | "smplify-cloud+keypoints",
//                 "self_check_mpere": MPERE of the mesh against its own rest-pose edges (0 for
//                                      a perfect articulated body; large = distorted mesh),
//                 "fit": {"termination", "iterations", "final_cost"}, "annotation_id",
//                 "seconds"}]}
// All coordinates in the frame's sensor frame (metres, z up).
//
// Engine: until the learned engine lands, Smplify-Cloud (hmr/solve/fit.h) from the crop's
// points, plus the annotation's keypoints when the dataset has them. A points-only fit cannot
// tell front from back by itself: it starts upright from `heading_starts` headings and keeps
// the lowest cost.
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/scene/localize.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/pose_prior.h"

namespace hmr {

enum class PersonFinder { kClusters, kBoxes, kSeeds };

struct PipelineOptions {
  LocalizeOptions localize;
  PersonFinder finder = PersonFinder::kClusters;
  std::vector<Eigen::Vector3d> seeds;  // for kSeeds
  FitOptions fit;
  int heading_starts = 4;
  int engine_points = 1024;   // crops are resampled to this many points (no padding for the fit)
  int min_points = 10;        // persons with fewer points are reported without a body
  bool use_keypoints = true;  // fit the annotation's keypoints when present
  int threads = 2;
  bool Check() const;
};

struct PersonResult {
  int id = 0;
  Box3 box;
  int num_points = 0;
  double distance = 0;
  bool reconstructed = false;
  BodyParams params;
  JointPositions joints = JointPositions::Zero();
  std::string engine;
  double self_check_mpere = 0;
  FitSummary fit;
  int annotation_id = -1;
  double seconds = 0;
};

struct FrameResult {
  std::string id, source, reader, finder, body_model;
  std::size_t points = 0, dropped_non_finite = 0, ground_points = 0;
  std::vector<PersonResult> persons;
  double read_ms = 0, localize_ms = 0, reconstruct_ms = 0;
};

FrameResult processFrame(const Frame& frame, const BodyModel& model, const PosePrior* prior,
                         const PipelineOptions& options);

inline constexpr int kFrameResultVersion = 1;
nlohmann::json frameResultToJson(const FrameResult& result);
// Throws InputError naming `what` when the JSON is not a version-1 frame result.
FrameResult frameResultFromJson(const nlohmann::json& json, const std::string& what);

}  // namespace hmr
