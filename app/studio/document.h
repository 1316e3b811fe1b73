#pragma once
// The studio's document, without Qt: the frames of the opened input, each person's body and the
// user's corrections, the engine calls (load, refit, add) and the annotation project file.
//
// Threads: loadFrame(), refit() and addPersonAt() are const and work on copies, so the window
// runs them on worker threads; only the GUI thread changes the document (install, edits).
//
// The project file (JSON, atomic saves through writeFileAtomically):
//   {"format": "hmr-studio-project", "version": 2,
//    "input": "...", "results": "..." (paths as given, or relative to the project's folder),
//    "body_model": "openbody", "saved_at": "2026-12-15T20:41:07Z",
//    "frames": [{"id": "000003", "persons": [
//       {"id": 2, "source": "engine" | "user", "deleted": false, "edited": true,
//        "box": {...}, "params": {"global_orient", "body_pose", "betas", "transl"},
//        "reference": {smplx keys} (the body the engine proposed, which corrections start from;
//                     absent in older projects: then "params"),
//        "keypoints": {"left_knee": [x, y, z], ...}  (the user-set ones, frame coordinates),
//        "engine": "lidar-hmr", "person_score": 0.93,
//        "num_points": 180, "distance": 8.4, "fit_cost": 0.21,
//        "changed_by": "user name", "changed_at": "2026-12-15T20:40:55Z",
//        "track_id": 4 (-1: none), "keyframe": false, "propagated_from": "000002" (or ""),
//        "shape_locked": false}]}]}
//   Version 1 projects (no track keys: the persons keep the results' track_id) are read too.
//   Frames not listed keep the engine's results. Coordinates are relative to the frame's origin
//   (as the results of `hmr run`).
#include <array>
#include <filesystem>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/core/control.h"
#include "hmr/frame/reader.h"
#include "hmr/scene/frame_source.h"
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"
#include "hmr/scene/verify.h"
#include "hmr/solve/pose_prior.h"
#include "hmr/solve/refit.h"

namespace hmr::studio {

inline constexpr int kProjectVersion = 2;

struct StudioPerson {
  PersonResult result;  // the current body (params, joints, mesh, crop, fit summary)
  // The body the engine proposed (or the user's click added): every correction refits from it
  // (hmr/solve/refit.h), so the body is a function of it, the corrections and the points.
  BodyParams reference;
  JointPositions keypoints = JointPositions::Zero();  // the user's keypoints where user_set
  std::array<bool, kNumJoints> user_set{};
  // The corrections changed and the final refit has not replaced `result` yet.
  bool refit_pending = false;
  bool deleted = false;
  bool added = false;   // added by the user (click), not found by the engine
  bool edited = false;  // moved keypoints or refitted
  // Tracks (session.h): a keyframe the interpolation keeps; the frame whose correction was
  // propagated here (or a keyframe interpolated from; -1 none); the shape kept at the
  // reference's betas in refits (the track's shape, locked).
  bool keyframe = false;
  int propagated_from = -1;
  bool shape_locked = false;
  std::string changed_by, changed_at;
  int userSetCount() const;
  Corrections corrections() const;
  // The same corrections and reference (what the final refit depends on).
  bool sameCorrections(const StudioPerson& other) const;
};

struct StudioFrame {
  bool loaded = false;
  Frame frame;          // points and annotations
  Localization ground;  // ground mask and clusters (for crops and click-to-add)
  FrameResult result;   // the engine's header fields (persons live in `persons`)
  std::vector<StudioPerson> persons;
};

struct DocumentOptions {
  PipelineOptions pipeline;
  RefitOptions refit;  // corrections (hmr/solve/refit.h); `hmr fit --init` has the same defaults
  std::string user = "user";  // changed_by
  // Scores found candidates (hmr/scene/verify.h); none: every candidate is reconstructed.
  std::shared_ptr<const PersonVerifier> verifier;
  // The learned engine, needed when pipeline.engine is lidar-hmr or lidar-hmr+fit (frames
  // without a cached result and click-to-add; refits stay Smplify-Cloud fits to the keypoints).
  BodyNetwork network;
};

class Document {
 public:
  Document(std::shared_ptr<const BodyModel> model, std::shared_ptr<const PosePrior> prior,
           DocumentOptions options = {});

  // Lists the frames of `input` (a file, a sequence or dataset folder; hmr::InputError when
  // none) and forgets everything else. `results` may be empty.
  void open(const std::filesystem::path& input, const std::filesystem::path& results);
  const std::filesystem::path& input() const { return input_; }
  const std::filesystem::path& results() const { return source_.resultsDir(); }
  std::size_t frameCount() const { return source_.size(); }
  const FrameRef& frameRef(std::size_t i) const { return source_.ref(i); }

  // Reads frame i, its cached result (results/<id>.json) or runs the engine, and applies the
  // project's saved corrections for it. Const: runs on a worker thread.
  StudioFrame loadFrame(std::size_t i, const Control& control = {}) const;
  bool hasCachedResult(std::size_t i) const;
  void install(std::size_t i, StudioFrame frame);  // GUI thread
  bool isLoaded(std::size_t i) const;
  StudioFrame& frame(std::size_t i);
  const StudioFrame& frame(std::size_t i) const;

  // The correction refit (refitBody) from the person's reference with its user-set keypoints
  // and its crop. kDrag starts from the body shown (faster options); kFinal from the reference.
  PersonResult refit(const StudioPerson& person, RefitMode mode, const Control& control = {}) const;
  // A new person around `seed` (frame coordinates): its cluster, crop and reconstruction.
  // hmr::InputError when no point lies near the seed.
  StudioPerson addPersonAt(const StudioFrame& frame, const Eigen::Vector3d& seed,
                           const Control& control = {}) const;
  // Stamps a person as changed now by the document's user.
  void touch(StudioPerson& person) const;

  // The project: every loaded frame's persons as above. save() writes atomically;
  // loadProject() opens the project's input and keeps the corrections for loadFrame().
  nlohmann::json projectJson(const std::filesystem::path& project_dir) const;
  void saveProject(const std::filesystem::path& path);
  // hmr::InputError naming the file and field on a bad project (nothing changes then).
  void loadProject(const std::filesystem::path& path);
  const std::filesystem::path& projectPath() const { return project_path_; }
  void forgetProjectPath() { project_path_.clear(); }  // a recovery file is not the project
  bool modified() const { return modified_; }
  void setModified(bool m = true) { modified_ = m; }

  const BodyModel& model() const { return *model_; }
  const PosePrior* prior() const { return prior_.get(); }
  const DocumentOptions& options() const { return options_; }

 private:
  std::shared_ptr<const BodyModel> model_;
  std::shared_ptr<const PosePrior> prior_;
  DocumentOptions options_;
  std::filesystem::path input_, project_path_;
  FrameSource source_;  // the frames, their annotations and the results folder
  std::vector<StudioFrame> frames_;
  std::map<std::string, nlohmann::json> saved_;  // frame id -> its persons from the project
  bool modified_ = false;
};

// Per-person exports: smplx-style parameters (.npz with global_orient (1,3), body_pose (1,69),
// betas (1,B), transl (1,3); or .json), the mesh (.obj/.ply), keypoints (.json: "joints" the
// user-set ones by name, as `hmr fit --keypoints` reads them, and "body_joints" the body's 24).
// Files are written atomically; hmr::IoError on failure.
void exportParams(const std::filesystem::path& path, const BodyParams& params);
void exportKeypoints(const std::filesystem::path& path, const StudioPerson& person);
// All of one person into `dir`: <frame>_person<id>.npz, .json (parameters), .obj (mesh),
// _keypoints.json, _engine.json (the reference body) and _points.pcd (the crop): `hmr fit
// --init X_engine.json --keypoints X_keypoints.json --points X_points.pcd` gives the body again.
void exportPerson(const std::filesystem::path& dir, const std::string& frame_id,
                  const StudioPerson& person, const BodyModel& model);
// One CSV row per person of the loaded frames: frame, id, points, distance, engine, cost,
// person score, MPERE (self), edited, deleted.
void exportMetricsCsv(const std::filesystem::path& path, const Document& document);

std::string nowIso8601();

}  // namespace hmr::studio
