// Durability: a process writing every kind of file the project writes is killed with SIGKILL
// at random moments, again and again; after each kill every file on disk must be a complete
// version (it loads, and its content is one consistent version), never older than what was
// there before the writer started (old or new, nothing in between).
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <nlohmann/json.hpp>
#include <random>
#include <thread>

#include "hmr/body/model_npz.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/sensor.h"
#include "synthetic_model.h"
#include "test_util.h"

namespace hmr {
namespace {

// The version a file holds; -1 when it does not exist. Fails the test when the file is not a
// complete, consistent version.
long versionOf(const std::filesystem::path& dir, const std::string& name) {
  const auto path = dir / name;
  if (!std::filesystem::exists(path)) return -1;
  if (name == "result.json") {
    const FrameResult r = frameResultFromJson(readJsonFile(path), name);
    EXPECT_EQ(r.id, fmt::format("v{}", r.points));
    return static_cast<long>(r.points);
  }
  if (name == "config.json") {
    const SensorModel s = sensorFromJson(readJsonFile(path), name);
    return std::stol(s.name.substr(1));
  }
  if (name == "shard.npz") {
    const auto values = readNpz(path).at("values").values<double>();
    EXPECT_EQ(values.size(), 100000u);
    EXPECT_EQ(values.front(), values.back());
    return static_cast<long>(values.back());
  }
  if (name == "model.npz") return static_cast<long>(loadBodyModel(path).data().v_template(0, 0));
  if (name == "frame.pcd") {
    const PointCloud c = readPcd(path);
    EXPECT_EQ(c.size(), 50000u);
    EXPECT_EQ(c.points.front().x(), c.points.back().x());
    return static_cast<long>(c.points.back().x());
  }
  if (name == "project.json") {  // the studio's annotation project
    const nlohmann::json j = readJsonFile(path);
    const nlohmann::json& person = j.at("frames").at(0).at("persons").at(0);
    const long id = person.at("id").get<long>();
    EXPECT_EQ(person.at("changed_by").get<std::string>(), fmt::format("v{}", id));
    EXPECT_EQ(j.at("format"), "hmr-studio-project");
    return id;
  }
  const TriangleMesh m = readMesh(path);
  EXPECT_EQ(m.vertices.rows(), 20000);
  EXPECT_EQ(m.vertices(0, 0), m.vertices(19999, 2));
  return static_cast<long>(m.vertices(0, 0));
}

TEST(Durability, EveryFileSurvivesSigkillAtRandomMoments) {
  test::TempDir dir;
  test::writeStickModelNpz(dir / "stick.npz");
  const char* names[] = {"result.json", "config.json", "shard.npz",   "model.npz",
                         "frame.pcd",   "mesh.ply",    "project.json"};
  std::map<std::string, long> last;
  for (const char* n : names) last[n] = -1;
  std::mt19937 rng(42);
  long next_version = 1;
  int kills = 0, torn_writes = 0;
  constexpr int kIterations = 100;
  for (int it = 0; it < kIterations; ++it) {
    int ready[2];
    ASSERT_EQ(pipe(ready), 0);
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      dup2(ready[1], 1);
      close(ready[0]);
      const std::string first = std::to_string(next_version);
      execl(HMR_DURABILITY_WRITER, HMR_DURABILITY_WRITER, dir.path().c_str(), first.c_str(),
            static_cast<char*>(nullptr));
      _exit(127);
    }
    close(ready[1]);
    // "ready\n" when the writer starts writing; the first run also waits for "wrote every
    // file\n" (every file exists at least once, however loaded the machine); later runs are
    // killed anywhere.
    const std::string expected = it == 0 ? "ready\nwrote every file\n" : "ready\n";
    std::string got;
    while (got.size() < expected.size()) {
      char c = 0;
      ASSERT_EQ(read(ready[0], &c, 1), 1) << "the writer stopped after '" << got << "'";
      got += c;
    }
    ASSERT_EQ(got, expected);
    close(ready[0]);
    std::this_thread::sleep_for(
        std::chrono::microseconds(std::uniform_int_distribution<int>(0, 40000)(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the writer ended by itself (status " << status << ")";
    ++kills;
    // Temp files left by the kill show it hit a write in progress.
    for (const auto& e : std::filesystem::directory_iterator(dir.path())) {
      if (e.path().string().find(".tmp.") != std::string::npos) {
        ++torn_writes;
        std::filesystem::remove(e.path());
        break;
      }
    }
    // This run wrote versions first_this_run, first_this_run + 1, ...; each file must hold
    // either the version it held before the run (last[n], the last completed one) or one of
    // these: never older, never a version nobody wrote.
    const long first_this_run = next_version;
    long newest = next_version;
    for (const char* n : names) {
      SCOPED_TRACE(std::string(n) + " after kill " + std::to_string(it));
      long v = -2;
      ASSERT_NO_THROW(v = versionOf(dir.path(), n));
      if (it > 0) {
        EXPECT_GE(v, 1);
      }
      EXPECT_GE(v, last[n]) << "the file went back from version " << last[n];
      EXPECT_TRUE(v == last[n] || v >= first_this_run)
          << "version " << v << " is neither the old one (" << last[n]
          << ") nor one this run wrote (>= " << first_this_run << ")";
      last[n] = v;
      newest = std::max(newest, v + 1);
    }
    next_version = newest;
  }
  EXPECT_EQ(kills, kIterations);
  // Many kills land in the middle of a write (temp files left behind): at least 1 in 20, so
  // that the versions above were checked after torn writes (10 of 100 measured in the
  // sanitizer build on a loaded machine, where the kill often comes before the first write).
  EXPECT_GE(torn_writes, kIterations / 20);
  std::printf("  %d kills, %d during a write, last version %ld\n", kills, torn_writes,
              next_version - 1);
}

}  // namespace
}  // namespace hmr
