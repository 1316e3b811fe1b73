#pragma once
// Body models as SMPL-layout .npz files (keys and shapes in shared/spec/DATA.md):
// v_template (V,3), f (F,3), shapedirs (V,3,B), posedirs (V,3,207) optional, J_regressor (24,V),
// weights (V,24), kintree_table (2,24). Only the first 10 shape components are used.
// Optional keys written by the project: mirror (V), hierarchy_parent_L and hierarchy_faces_L
// for L = 1..9 (the vertex hierarchy).
// loadBodyModel throws hmr::InputError naming the file and key; saveBodyModel writes atomically.
#include <filesystem>

#include "hmr/body/body_model.h"

namespace hmr {

inline constexpr int kMaxBetas = 10;

BodyModel loadBodyModel(const std::filesystem::path& path);
void saveBodyModel(const std::filesystem::path& path, const BodyModelData& data);

}  // namespace hmr
