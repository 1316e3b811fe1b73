#pragma once
// The scene layer's data: what the studio, the light viewer (hmr-view) and `hmr render` draw,
// built from engine data (a frame, its results, the body model). No VTK, Qt or GLFW here; the
// drawing is in renderer.h.
#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/frame/frame.h"
#include "hmr/metrics/metrics.h"
#include "hmr/scene/pipeline.h"

namespace hmr::widgets {

// Metrics shown beside a person. Distances in metres.
struct PersonMetrics {
  int points = 0;
  double distance = 0;
  bool has_truth = false;  // ground truth found (annotation_id matched an annotation with params)
  double mpjpe = 0, mpvpe = 0, mpere = 0;  // against ground truth (when has_truth)
  double self_mpere = 0;                   // against the body's own rest-pose edges
};

// One person as drawn, in the frame's coordinates (relative to the cloud's origin).
struct PersonLayer {
  int id = 0;
  Box3 box;
  bool reconstructed = false;
  Points3 vertices;  // the body mesh (empty unless reconstructed)
  Faces3 faces;      // its faces when they are not SceneData::faces (a mesh file's own)
  JointPositions joints = JointPositions::Zero();
  Eigen::Vector3d facing = Eigen::Vector3d::UnitX();  // horizontal unit direction of the front
  // Per-face relative edge error (MPERE per face): against ground truth when the frame has it,
  // else against the body model's rest-pose edges for the same betas. NaN: not measured.
  std::vector<double> face_error;
  bool face_error_from_truth = false;
  EdgeErrors edge_error;    // per edge, against the same reference (drawn with mpere_edges)
  std::vector<int> points;  // indices of the frame's points that belong to this person
  std::vector<Eigen::Vector3d> markers;  // keypoints the user set (the studio), drawn red
  PersonMetrics metrics;
};

struct SceneData {
  PointCloud cloud;
  std::vector<char> is_ground;   // per point (empty: unknown)
  std::vector<int> point_owner;  // per point: index into persons, -1 for none
  // Per point, how sure the engine is that it belongs to a person, in [0, 1] (-1: not a
  // person's point). The learned engine's segmentation gives it; for Smplify-Cloud bodies it is
  // how well the body explains the point: exp(-d^2 / (2 (5 cm)^2)), d its distance to the
  // body's nearest vertex (the per-point form of person_score). Empty: unknown.
  std::vector<float> confidence;
  std::vector<PersonLayer> persons;
  Faces3 faces;  // the body model's faces
};

// Builds the scene from a frame and its results (from processFrame or a results folder:
// vertices missing there are recomputed with the model; a missing ground mask is recomputed).
SceneData buildScene(Frame frame, const FrameResult& result, const BodyModel& model);
// One person's layer from its result: mesh, facing, per-face errors and metrics (against the
// annotation matched by annotation_id in `truth` when it has parameters). Points not assigned.
// `level` > 0 draws that level of the model's vertex hierarchy (coarse-to-fine) with its own
// faces and edge errors; the metrics stay those of the full mesh.
PersonLayer personLayer(const PersonResult& result, const std::vector<PersonAnnotation>& truth,
                        const BodyModel& model, int level = 0);
// (Re)assigns person k the non-ground points in its box (+5 cm): points, point_owner, and
// their confidence from the body.
void assignPoints(SceneData& scene, std::size_t k);

// Mesh and point files (OBJ/PLY) drawn side by side, one column each: `columns[c]` lists the
// files of column c (points over a mesh). Model-frame files (y up, the body facing +z) are turned
// z up, facing +x; `zup` files (sensor frame) are kept and face the sensor. Each column becomes
// a person (reconstructed when it has a mesh) owning its points; `labels` name the columns.
SceneData meshColumns(const std::vector<std::vector<std::string>>& columns, bool zup);

// Index into scene.persons of the person with `id`; hmr::InputError listing the ids otherwise.
std::size_t personIndex(const SceneData& scene, int id);

// "12 pts, 8.3 m | MPJPE 2.1 cm MPVPE 2.4 cm MPERE 0.051" (truth) or "... | self-MPERE 0.02".
std::string metricsText(const PersonLayer& person);

}  // namespace hmr::widgets
