#pragma once
// Shared test helpers: a temporary folder per test and geometric matchers.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <Eigen/Core>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

namespace hmr::test {

// A shell command's exit status (-1 when it did not exit normally) and its stdout and stderr.
struct ShellRun {
  int status = -1;
  std::string output;
};
inline ShellRun runShell(const std::string& command) {
  ShellRun r;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return r;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), pipe) != nullptr) r.output += buf.data();
  const int status = pclose(pipe);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return r;
}

// A fresh folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = "hmr_test";
    if (info != nullptr) name += std::string("_") + info->test_suite_name() + "_" + info->name();
    path_ = std::filesystem::temp_directory_path() /
            (name + "_" + std::to_string(std::random_device{}()));
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

inline void writeText(const std::filesystem::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

inline std::string readText(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// Expects `statement` to throw `Exception` whose message contains `fragment`.
#define HMR_EXPECT_THROW_WITH(statement, Exception, fragment)                         \
  do {                                                                                \
    try {                                                                             \
      statement;                                                                      \
      ADD_FAILURE() << "expected " #Exception " containing \"" << (fragment) << "\""; \
    } catch (const Exception& e) {                                                    \
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos)              \
          << "message: " << e.what();                                                 \
    }                                                                                 \
  } while (0)

// Angle between two rotations is below `tolerance` radians.
inline ::testing::AssertionResult IsNearRotation(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b,
                                                 double tolerance) {
  // |Ra - Rb|_F = 2 sqrt(2) sin(angle / 2): accurate for small angles, unlike acos of the trace.
  const double angle = 2.0 * std::asin(std::min(1.0, (a - b).norm() / (2.0 * std::sqrt(2.0))));
  if (angle <= tolerance) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure()
         << "rotations differ by " << angle << " rad (tolerance " << tolerance << ")";
}

}  // namespace hmr::test
