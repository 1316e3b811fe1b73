#pragma once
// Triangle-mesh files. Writers pick the format from the extension (.obj: Wavefront text,
// .ply: binary little-endian PLY) and write atomically. Readers throw hmr::InputError naming the
// file and line (OBJ) or byte offset (PLY); writers throw hmr::IoError or, for an unknown
// extension, hmr::InputError.
#include <filesystem>
#include <string>
#include <vector>

#include "hmr/core/types.h"

namespace hmr {

struct TriangleMesh {
  Points3 vertices;
  Faces3 faces;  // 0-based vertex indices
};

void writeMesh(const std::filesystem::path& path, const Points3& vertices, const Faces3& faces);

// A Wavefront OBJ as written by modelling tools: positions and polygons (any vertex count),
// each polygon tagged with the group ('g') it belongs to. Texture and normal indices are ignored.
struct ObjFile {
  std::vector<Eigen::Vector3d> positions;
  std::vector<std::vector<int>> polygons;  // 0-based position indices
  std::vector<int> polygon_group;          // index into group_names, -1 before any 'g'
  std::vector<std::string> group_names;
};

ObjFile readObj(const std::filesystem::path& path);

// Reads an OBJ (polygons fan-triangulated) or a PLY (ascii or binary little endian) mesh.
TriangleMesh readMesh(const std::filesystem::path& path);

}  // namespace hmr
