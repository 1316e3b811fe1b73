#pragma once
// A LiDAR frame as the scene pipeline sees it: the points in the sensor frame (metres, z up)
// and whatever annotations came with the file or its dataset (boxes, keypoints, body
// parameters). Readers (plugins/) produce frames; the pipeline finds and reconstructs people.
#include <Eigen/Core>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <optional>
#include <string>
#include <vector>

#include "hmr/body/body_params.h"
#include "hmr/body/keypoints.h"
#include "hmr/io/point_cloud.h"

namespace hmr {

// An upright box: centre, extent along its own x (length), y (width), z (height), and the
// rotation of its x axis about z (radians, counter-clockwise from the sensor's x).
struct Box3 {
  Eigen::Vector3d center = Eigen::Vector3d::Zero();
  Eigen::Vector3d size = Eigen::Vector3d::Zero();
  double yaw = 0;
  bool contains(const Eigen::Vector3d& p, double margin = 0) const;
};

// A box as JSON, the one form results, generated scenes and dataset annotations use:
// {"center": [x, y, z], "size": [l, w, h], "yaw": radians}. Reading takes a missing "yaw" as 0
// and throws InputError naming `what` unless the values are finite and the sizes >= 0.
nlohmann::json boxToJson(const Box3& box);
Box3 boxFromJson(const nlohmann::json& json, const std::string& what);

// One annotated person. Keypoints feed the engine (the fit uses them); body parameters and
// joints are ground truth, used only to evaluate.
struct PersonAnnotation {
  int id = 0;
  std::optional<Box3> box;
  KeypointSet keypoints;  // count() == 0 when none
  std::optional<BodyParams> params;
  int num_points = -1;  // the person's returns, when the dataset says (-1: unknown)
};

struct Frame {
  std::filesystem::path source;
  std::string reader;  // name of the reader that produced it
  PointCloud cloud;
  std::vector<PersonAnnotation> persons;
  bool single_person = false;      // the cloud is one segmented person (LiDARHuman26M)
  std::size_t points_in_file = 0;  // before non-finite points were dropped
  std::size_t dropped_non_finite = 0;
};

}  // namespace hmr
