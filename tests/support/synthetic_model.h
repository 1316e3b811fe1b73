#pragma once
// Small synthetic models for tests, so no restricted file is needed.
//  - icosphere(n): a closed genus-0 triangle mesh, mirror-symmetric in x.
//  - writeStickModelNpz(): an SMPL-layout .npz of a "stick figure": one octahedron per joint at
//    SMPL-like joint positions, each rigidly skinned to its joint, with the joint regressor taking
//    the octahedron's mean, random shape and (optionally) pose blend shapes.
#include <Eigen/Core>
#include <array>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>

#include "hmr/core/types.h"
#include "hmr/io/npy.h"

namespace hmr::test {

struct SimpleMesh {
  Points3 vertices;
  Faces3 faces;
  std::vector<int> mirror;  // x -> -x vertex map
};

inline SimpleMesh icosphere(int subdivisions) {
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  std::vector<Eigen::Vector3d> v = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0},
                                    {0, -1, t}, {0, 1, t}, {0, -1, -t}, {0, 1, -t},
                                    {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  for (auto& p : v) p.normalize();
  std::vector<std::array<int, 3>> f = {{0, 11, 5}, {0, 5, 1},  {0, 1, 7},   {0, 7, 10}, {0, 10, 11},
                                       {1, 5, 9},  {5, 11, 4}, {11, 10, 2}, {10, 7, 6}, {7, 1, 8},
                                       {3, 9, 4},  {3, 4, 2},  {3, 2, 6},   {3, 6, 8},  {3, 8, 9},
                                       {4, 9, 5},  {2, 4, 11}, {6, 2, 10},  {8, 6, 7},  {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::map<std::pair<int, int>, int> mid;
    auto midpoint = [&](int a, int b) {
      const auto key = std::make_pair(std::min(a, b), std::max(a, b));
      const auto it = mid.find(key);
      if (it != mid.end()) return it->second;
      v.push_back((v[static_cast<std::size_t>(a)] + v[static_cast<std::size_t>(b)]).normalized());
      return mid[key] = static_cast<int>(v.size()) - 1;
    };
    std::vector<std::array<int, 3>> next;
    for (const auto& tri : f) {
      const int a = midpoint(tri[0], tri[1]), b = midpoint(tri[1], tri[2]),
                c = midpoint(tri[2], tri[0]);
      next.push_back({tri[0], a, c});
      next.push_back({tri[1], b, a});
      next.push_back({tri[2], c, b});
      next.push_back({a, b, c});
    }
    f = next;
  }
  SimpleMesh m;
  m.vertices.resize(static_cast<Eigen::Index>(v.size()), 3);
  for (std::size_t i = 0; i < v.size(); ++i)
    m.vertices.row(static_cast<Eigen::Index>(i)) = v[i].transpose();
  m.faces.resize(static_cast<Eigen::Index>(f.size()), 3);
  for (std::size_t i = 0; i < f.size(); ++i)
    m.faces.row(static_cast<Eigen::Index>(i)) << f[i][0], f[i][1], f[i][2];
  m.mirror.resize(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) {
    Eigen::Vector3d target = v[i];
    target.x() = -target.x();
    double best = 1e9;
    for (std::size_t j = 0; j < v.size(); ++j) {
      const double d = (v[j] - target).norm();
      if (d < best) {
        best = d;
        m.mirror[i] = static_cast<int>(j);
      }
    }
  }
  return m;
}

// SMPL-like rest joint positions (metres, y up) for the 24 joints.
inline Points3 stickJoints() {
  Points3 j(24, 3);
  j << 0, 0, 0, 0.08, -0.08, 0, -0.08, -0.08, 0, 0, 0.1, 0, 0.1, -0.45, 0, -0.1, -0.45, 0, 0, 0.22,
      0, 0.1, -0.85, 0, -0.1, -0.85, 0, 0, 0.3, 0, 0.1, -0.9, 0.12, -0.1, -0.9, 0.12, 0, 0.5, 0,
      0.07, 0.42, 0, -0.07, 0.42, 0, 0, 0.6, 0, 0.17, 0.45, 0, -0.17, 0.45, 0, 0.43, 0.45, 0, -0.43,
      0.45, 0, 0.68, 0.45, 0, -0.68, 0.45, 0, 0.76, 0.45, 0, -0.76, 0.45, 0;
  return j;
}

struct StickModelOptions {
  int shape_components = 10;  // stored count (SMPL v1.1 stores 300)
  bool posedirs = false;
  bool faces_uint32 = true;
  bool shapedirs_float32 = true;
  unsigned seed = 1;
};

// Fills an archive in SMPL's layout. 6 vertices per joint: joint +- 2 cm along each axis.
inline NpzArchive stickModelArchive(const StickModelOptions& o = {}) {
  const Points3 joints = stickJoints();
  const std::size_t v = 24 * 6;
  std::vector<double> vt, weights(v * 24, 0.0), reg(24 * v, 0.0);
  std::vector<std::uint32_t> faces;
  const int octa[8][3] = {{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                          {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  for (int k = 0; k < 24; ++k) {
    for (int s = 0; s < 6; ++s) {
      Eigen::RowVector3d p = joints.row(k);
      p[s / 2] += (s % 2 == 0 ? 0.02 : -0.02);
      vt.insert(vt.end(), {p[0], p[1], p[2]});
      const std::size_t idx = static_cast<std::size_t>(6 * k + s);
      weights[idx * 24 + static_cast<std::size_t>(k)] = 1.0;
      reg[static_cast<std::size_t>(k) * v + idx] = 1.0 / 6.0;
    }
    for (const auto& t : octa) {
      for (const int c : t) faces.push_back(static_cast<std::uint32_t>(6 * k + c));
    }
  }
  std::mt19937 rng(o.seed);
  std::normal_distribution<double> noise(0.0, 0.01);
  const auto b = static_cast<std::size_t>(o.shape_components);
  std::vector<double> shapedirs(v * 3 * b);
  for (double& x : shapedirs) x = noise(rng);
  NpzArchive a;
  a["v_template"] = NpyArray::fromValues<double>({v, 3}, vt);
  if (o.faces_uint32) {
    a["f"] = NpyArray::fromValues<std::uint32_t>({faces.size() / 3, 3}, faces);
  } else {
    a["f"] = NpyArray::fromValues<std::int64_t>(
        {faces.size() / 3, 3}, std::vector<std::int64_t>(faces.begin(), faces.end()));
  }
  if (o.shapedirs_float32) {
    a["shapedirs"] = NpyArray::fromValues<float>(
        {v, 3, b}, std::vector<float>(shapedirs.begin(), shapedirs.end()));
  } else {
    a["shapedirs"] = NpyArray::fromValues<double>({v, 3, b}, shapedirs);
  }
  if (o.posedirs) {
    std::vector<double> pd(v * 3 * 207);
    for (double& x : pd) x = noise(rng);
    a["posedirs"] = NpyArray::fromValues<double>({v, 3, 207}, pd);
  }
  a["J_regressor"] = NpyArray::fromValues<double>({24, v}, reg);
  a["weights"] = NpyArray::fromValues<double>({v, 24}, weights);
  std::vector<std::int64_t> kin = {4294967295LL, 0,  0,  0,  1,  2,  3,  4,  5, 6, 7, 8, 9, 9, 9,
                                   12,           13, 14, 16, 17, 18, 19, 20, 21};
  for (int k = 0; k < 24; ++k) kin.push_back(k);
  a["kintree_table"] = NpyArray::fromValues<std::int64_t>({2, 24}, kin);
  return a;
}

inline void writeStickModelNpz(const std::filesystem::path& path, const StickModelOptions& o = {}) {
  writeNpz(path, stickModelArchive(o), true);
}

}  // namespace hmr::test
