#pragma once
// What the command-line tests share: running the real `hmr`, its test data, crops and results.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "document.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/sim/synth.h"
#include "shared_dirs.h"
#include "test_util.h"

namespace hmr {

using CliRun = test::ShellRun;

// `env`: variable assignments for the shell, e.g. "HMR_MODEL=x.npz ".
inline CliRun runHmr(const std::string& args, const std::string& env = "") {
  return test::runShell(env + std::string(HMR_EXE) + " " + args);
}

inline const std::string kData = HMR_CLI_DATA;

// A generated sample's points as a PLY point cloud (the crop `hmr fit --points` reads).
inline void writeCropPly(const PersonSample& s, const std::filesystem::path& path) {
  Points3 points(static_cast<Eigen::Index>(s.points.size()), 3);
  for (std::size_t i = 0; i < s.points.size(); ++i)
    points.row(static_cast<Eigen::Index>(i)) = s.points[i].cast<double>().transpose();
  writeMesh(path, points, Faces3(0, 3));
}

// Strips what differs between runs (timings) from a result.
inline nlohmann::json withoutTimings(nlohmann::json j) {
  j.erase("timings_ms");
  for (auto& p : j.at("persons")) {
    p.erase("seconds");
    if (p.contains("fit")) p["fit"].erase("seconds");
  }
  return j;
}

// Two .npz files hold the same arrays (names, dtypes, shapes) with values within `tolerance`
// (absolute). Byte equality is not asked: glibc picks its libm kernels by the CPU (FMA, AVX-512),
// so the same binary and inputs differ in the last bits from one machine to the next (seen
// here: 7e-13 in OpenBody's template, 5e-6 in 205 of its joint-regressor weights, 3e-12 in the
// prior's precision factors).
inline void expectNpzClose(const std::filesystem::path& built, const std::filesystem::path& shipped,
                           double tolerance, const std::string& stale) {
  const NpzArchive a = readNpz(built), b = readNpz(shipped);
  ASSERT_EQ(a.size(), b.size()) << stale;
  for (const auto& [name, x] : b) {
    ASSERT_TRUE(a.count(name)) << name << " is missing; " << stale;
    const NpyArray& y = a.at(name);
    ASSERT_EQ(x.shape, y.shape) << name << "; " << stale;
    ASSERT_EQ(x.dtype, y.dtype) << name << "; " << stale;
    if (x.dtype != DType::kFloat64 && x.dtype != DType::kFloat32) {
      EXPECT_TRUE(x.bytes == y.bytes) << name << "; " << stale;
      continue;
    }
    const std::vector<double> u = x.values<double>(), v = y.values<double>();
    double worst = 0;
    for (std::size_t i = 0; i < u.size(); ++i) worst = std::max(worst, std::abs(u[i] - v[i]));
    EXPECT_LE(worst, tolerance) << name << ": largest difference; " << stale;
  }
}

// Another valid pose prior: the shipped one with every component's mean moved by 0.4 rad.
inline std::filesystem::path movedPosePrior(const test::TempDir& dir) {
  NpzArchive prior = readNpz(std::filesystem::path(HMR_TEST_RESOURCES) / "pose_prior.npz");
  std::vector<double> means = prior.at("means").values<double>();
  for (double& v : means) v += 0.4;
  prior["means"] = NpyArray::fromValues(prior.at("means").shape, means);
  const std::filesystem::path file = dir / "moved_prior.npz";
  writeNpz(file, prior);
  return file;
}

}  // namespace hmr
