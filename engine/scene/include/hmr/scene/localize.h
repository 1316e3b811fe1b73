#pragma once
// Finding people in a LiDAR frame (sensor frame, z up, metres).
//
// 1. Ground: the plane is fitted per square region (ground_cell_m) to the region's lowest
//    points (least squares, refitted twice to its inliers); a region whose plane lies far above
//    its neighbours' (only a car roof or a wall was seen there) takes their median instead.
//    Points less than ground_band_m above their region's plane are ground.
// 2. Euclidean clustering (PCL) of the other points within max_range_m.
// 3. Merging of split persons: clusters whose footprints nearly touch (merge_gap_m) are merged
//    when the union still has a person's size.
// 4. A size/shape filter: top 0.7-2.3 m above the ground (people bend), bottom within 1.6 m
//    of it, at least 0.35 m tall, footprint at most 1.5 x 1.1 m (walking strides and arms
//    included) and at least 0.1 m and 0.15 x its length thick; if cut off by the top of the field
//    of view, at least 0.35 m long (not a pole) with a head-wide cut (not a wall).
// Or the person is given: by a box (a label file) or a seed point (the studio's click-to-add).
// Each person becomes a crop: the points in its box +- crop_margin_m (the reference's crop)
// that are not ground, or those in a 2 m cube around its centre.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/frame/frame.h"

namespace hmr {

template <class T>
class JsonFields;  // hmr/io/json_file.h

struct LocalizeOptions {
  double ground_cell_m = 2.0;
  double ground_band_m = 0.15;
  double cluster_tolerance_m = 0.35;
  int min_cluster_points = 8;
  double max_range_m = 60;
  double merge_gap_m = 0.35;
  double min_top_m = 0.7, max_top_m = 2.3;
  double max_bottom_m = 1.6;
  double min_extent_m = 0.35;
  double max_length_m = 1.5, max_width_m = 1.1;
  // Thinner than this, or than min_flatness x its length, is a surface (a car side, a wall).
  double min_width_m = 0.1, min_flatness = 0.15;
  // Objects whose top reaches the highest beam (within fov_margin_deg) are cut off by the field
  // of view: poles and walls seen up to the beam look person-high. Such an object is refused
  // unless its footprint is at least truncated_min_length_m long and its top 0.15 m at most
  // truncated_max_top_m wide (a close person whose head is above the top beam: a head-wide
  // cut; a 0.2 m pole: too small; a wall: a wide cut).
  bool reject_fov_truncated = true;
  double fov_margin_deg = 0.4;
  double truncated_min_length_m = 0.35, truncated_max_top_m = 0.55;
  // Two people side by side or passing close are often one cluster, too long for one person.
  // With split_pairs, a cluster of a person's height up to twice max_length_m long is cut
  // across its long axis at the emptiest place between 30% and 70% of its length, and kept as
  // two candidates when both halves look like persons (the verifier judges each). Off by
  // default until the figures measured with the default localisation are measured again
  // (docs/accuracy.md#real-frames).
  bool split_pairs = false;
  double crop_margin_m = 0.2;
  bool cube_crop = false;       // a 2 m cube around the centre instead of box + margin
  double foot_height_m = 0.06;  // crops keep points this far above the ground (feet)
  std::string Check() const;    // "" when valid, else what is wrong (hmr/core/error.h)
  bool operator==(const LocalizeOptions&) const = default;
};
// As JSON, every field by its name; reading starts from the defaults, takes the keys present and
// checks the result (hmr::InputError naming `what` and the key; unknown keys are refused).
nlohmann::json toJson(const LocalizeOptions& options);
LocalizeOptions localizeOptionsFromJson(const nlohmann::json& json, const std::string& what);
const JsonFields<LocalizeOptions>& localizeOptionsFields();

// The ground model of a frame.
class GroundModel {
 public:
  static GroundModel fit(const PointCloud& cloud, const LocalizeOptions& options);
  double height(double x, double y) const;  // ground z under (x, y)
  // Height of p above the ground.
  double above(const Eigen::Vector3f& p) const { return p.z() - height(p.x(), p.y()); }

 private:
  double cell_ = 2, x0_ = 0, y0_ = 0;
  int nx_ = 0, ny_ = 0;
  std::vector<Eigen::Vector3d> planes_;  // z = a x + b y + c per cell
  double fallback_ = 0;
};

struct PersonCandidate {
  Box3 box;                    // tight oriented box of the person's points
  std::vector<int> indices;    // the person's points (non-ground) in the cloud
  double ground_z = 0;         // ground height under the centre
  double distance = 0;         // horizontal distance of the centre from the sensor
  double verifier_score = -1;  // P(person) from the verifier (hmr/scene/verify.h); -1 unscored
};

struct LocalizeStats {
  std::size_t ground_points = 0;
  int clusters = 0;  // before merging and filtering
  int merged = 0;    // merges done
  int split = 0;     // clusters split in two (LocalizeOptions::split_pairs)
  double ground_ms = 0, cluster_ms = 0, total_ms = 0;
};

struct Localization {
  GroundModel ground;
  std::vector<char> is_ground;  // per point
  std::vector<PersonCandidate> persons;
  // Every cluster after merging, persons and refused objects alike (point indices; empty for
  // given boxes or seeds): a viewer shows them, click-to-add picks one.
  std::vector<std::vector<int>> clusters;
  LocalizeStats stats;
};

// Ground removal, clustering, merging, filtering.
Localization localizePersons(const PointCloud& cloud, const LocalizeOptions& options = {});
// Ground only (for given boxes or seeds).
Localization removeGround(const PointCloud& cloud, const LocalizeOptions& options = {});

// The person whose box is given (points inside box + crop margin, not ground).
PersonCandidate personInBox(const PointCloud& cloud, const Localization& ground, const Box3& box,
                            const LocalizeOptions& options = {});
// The person around a seed point: the non-ground points within 1 m horizontally of the seed,
// grown by Euclidean clustering from the point nearest the seed. Throws InputError when no
// point lies within 1 m.
PersonCandidate personAtSeed(const PointCloud& cloud, const Localization& ground,
                             const Eigen::Vector3d& seed, const LocalizeOptions& options = {});

// A person's crop as the engine takes it: its points (relative to the frame's origin, which
// `cloud.origin` repeats), its box and its horizontal distance from the sensor.
struct Crop {
  PointCloud cloud;
  Box3 box;
  double distance = 0;
  Eigen::Vector3f centre = Eigen::Vector3f::Zero();  // bounding-box centre of the points
};
Crop makeCrop(const PointCloud& cloud, const Localization& ground, const PersonCandidate& person,
              const LocalizeOptions& options = {});

// The engine's fixed-size input (REFERENCE.md): more points are subsampled at random, fewer are
// padded with random duplicates when `pad` is set. Deterministic for a seed.
std::vector<Eigen::Vector3f> resamplePoints(const std::vector<Eigen::Vector3f>& points,
                                            std::size_t count, std::uint64_t seed, bool pad);

}  // namespace hmr
