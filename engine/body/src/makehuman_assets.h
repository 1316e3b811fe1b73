#pragma once
// Readers for the CC0 MakeHuman hm08 assets (shared/makehuman/README.md). Internal to the body
// layer: only the OpenBody builder uses them. Coordinates are MakeHuman's: decimetres, y up,
// x to the body's left, z forward. Throws hmr::InputError naming the file on bad input.
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include "hmr/core/types.h"

namespace hmr::detail {

struct MakeHumanBone {
  std::string name;
  std::string parent;
  std::vector<int> head_vertices;  // the bone head is the mean of these base-mesh vertices
};

struct MakeHumanAssets {
  std::filesystem::path root;
  Points3 base;           // all base-mesh vertices (body, helpers, cubes)
  int body_vertices = 0;  // vertices 0 .. body_vertices-1 form the body group
  std::vector<std::array<int, 4>> body_quads;
  std::vector<int> mirror;           // left/right vertex map of the whole base mesh
  std::vector<MakeHumanBone> bones;  // game_engine rig
  std::map<std::string, std::vector<std::pair<int, double>>> bone_weights;
};

MakeHumanAssets loadMakeHumanAssets(const std::filesystem::path& root);

// A shape target: sparse per-vertex offsets in decimetres.
struct ShapeTarget {
  std::vector<int> vertex;
  std::vector<Eigen::Vector3d> offset;
};
ShapeTarget readShapeTarget(const std::filesystem::path& path);

}  // namespace hmr::detail
