#pragma once
// Box annotations in the JSON files other tools write beside a frame.
//
// The boxes JSON (our nuScenes and Argoverse 2 exports, docs/formats.md), `<name>.boxes.json`
// beside the cloud (the cloud's name without `.pcd.bin`, `.bin` or `.pcd`):
//   {"objects": [{"category": "pedestrian" | "human.pedestrian.adult" | ..., "center": [x, y, z]
//                 (box centre, sensor frame), "size_lwh": [l, w, h], "yaw": radians about z
//                 from +x, "num_lidar_pts": n}, ...]}
// Objects whose category is `pedestrian` or starts with `human.pedestrian` become persons.
//
// SUSTechPOINTS labels (`<scene>/label/<frame>.json`, as that annotation tool writes them): an
// array of {"obj_type", "obj_id", "psr": {"position": {x, y, z} (box centre), "scale": {x, y, z}
// (length, width, height), "rotation": {x, y, z} (z = yaw)}} in the LiDAR frame; `Pedestrian` and
// `Rider` objects become persons (a numeric obj_id is kept as the person's id where no earlier
// person has it).
//
// Both throw hmr::InputError naming the file and the object.
#include <filesystem>
#include <vector>

#include "hmr/frame/frame.h"

namespace hmr {

std::filesystem::path boxesJsonBeside(const std::filesystem::path& cloud);
std::vector<PersonAnnotation> readBoxesJson(const std::filesystem::path& path);

// `<scene>/label/<stem>.json` for `<scene>/lidar/<stem>.<ext>`; empty when the cloud is not in a
// folder named `lidar`.
std::filesystem::path sustechLabelFor(const std::filesystem::path& cloud);
std::vector<PersonAnnotation> readSustechLabels(const std::filesystem::path& path);

// Sets num_points of the boxed persons that have none (-1) to the cloud's points in the box (for
// labels that do not say, as SUSTechPOINTS'; the points are relative to cloud.origin, the boxes
// in file coordinates).
void countPointsInBoxes(const PointCloud& cloud, std::vector<PersonAnnotation>& persons);

}  // namespace hmr
