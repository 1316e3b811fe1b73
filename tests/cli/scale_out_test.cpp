// Scale-out, with real processes: `hmr train` data-parallel over two ranks on localhost (c10d
// Gloo), a rank killed or stopped mid-run, --resume at another world size; `hmr run` in three
// shards as three processes and `hmr merge`.
#include "cli_support.h"

#ifdef HMR_HAVE_NET
namespace hmr {
namespace {

const std::string kHmr = HMR_EXE;

using Shell = test::ShellRun;
Shell shell(const std::string& command) {
  return test::runShell(command);
}

// A port per test process and call, so parallel ctest runs do not meet.
int freshPort() {
  static int next = 20000 + static_cast<int>(getpid() % 20000);
  return next++;
}

std::string read(const std::filesystem::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

std::vector<nlohmann::json> logLines(const std::filesystem::path& log) {
  std::vector<nlohmann::json> lines;
  std::ifstream f(log);
  for (std::string line; std::getline(f, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

// step -> its logged line.
std::map<int, nlohmann::json> steps(const std::filesystem::path& log) {
  std::map<int, nlohmann::json> s;
  for (const auto& l : logLines(log)) {
    if (l.contains("loss")) s[l.at("step").get<int>()] = l;
  }
  return s;
}

// Every rank's weights checksum agreed wherever rank 0 logged them; how many such lines.
int checkReplicas(const std::filesystem::path& log, int world) {
  int lines = 0;
  for (const auto& l : logLines(log)) {
    if (!l.contains("weights_checksums")) continue;
    ++lines;
    const auto& sums = l.at("weights_checksums");
    EXPECT_EQ(static_cast<int>(sums.size()), world) << l.dump();
    for (const auto& s : sums) EXPECT_EQ(s, sums[0]) << "ranks disagree: " << l.dump();
  }
  return lines;
}

// Two ranks on localhost in one shell line: rank 1 in the background; both statuses.
std::string twoRanks(const std::string& args, int port, const std::filesystem::path& dir) {
  const std::string common = fmt::format(
      "{} train {} --world-size 2 --master-port {} --dist-timeout 120 "
      "--threads 1 --quiet",
      kHmr, args, port);
  return fmt::format(
      "{0} --rank 1 > {1}/rank1.log 2>&1 & r1=$!; {0} --rank 0 > {1}/rank0.log 2>&1; "
      "s0=$?; wait $r1; s1=$?; echo \"status $s0 $s1\"",
      common, dir.string());
}

// The training config: resources/train_small.json with a log line per step, a PRN batch that
// two ranks split unevenly (8 + 7) and a short mesh stage.
std::filesystem::path smallConfig(const std::filesystem::path& dir) {
  nlohmann::json c = readJsonFile(std::string(HMR_SOURCE_RESOURCES) + "/train_small.json");
  c["prn_steps"] = 6;
  c["e2e_steps"] = 2;
  c["prn_batch"] = 15;
  c["e2e_batch"] = 4;
  c["log_steps"] = 1;
  c["checkpoint_steps"] = 2;
  c["val_steps"] = 6;
  c["val_samples"] = 6;
  const auto path = dir / "train_small_dp.json";
  std::ofstream(path) << c.dump(2);
  return path;
}

// Two ranks follow one process with the same global batch: the same losses and terms (to float
// rounding, step after step), the same weights on both ranks at every checkpoint step; a run of
// two ranks resumes in one process and goes on as the one-process run does.
TEST(ScaleOut, TwoRanksTrainAsOneProcessWithTheSameBatch) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const auto config = smallConfig(dir.path());
  const std::string cfg = " --config " + config.string();
  Shell one = shell(
      fmt::format("{} train{} --out {} --threads 1 --quiet", kHmr, cfg, (dir / "one").string()));
  ASSERT_EQ(one.status, 0) << one.output;
  // Two ranks for the PRN stage's 6 steps, then one process for the mesh stage.
  Shell two = shell(
      twoRanks(cfg + " --max-steps 6 --out " + (dir / "two").string(), freshPort(), dir.path()));
  ASSERT_NE(two.output.find("status 0 0"), std::string::npos)
      << two.output << read(dir / "rank0.log") << read(dir / "rank1.log");
  EXPECT_NE(read(dir / "rank0.log").find("data-parallel: 2 ranks (flags)"), std::string::npos);
  EXPECT_EQ(read(dir / "rank1.log").find("loss:"), std::string::npos) << "rank 1 reports nothing";
  EXPECT_GE(checkReplicas(dir / "two" / "train.log", 2), 4);  // start, steps 2, 4, 6 and the end
  Shell rest = shell(fmt::format("{} train{} --out {} --resume --threads 1 --quiet", kHmr, cfg,
                                 (dir / "two").string()));
  ASSERT_EQ(rest.status, 0) << rest.output;

  const auto a = steps(dir / "one" / "train.log"), b = steps(dir / "two" / "train.log");
  ASSERT_EQ(a.size(), 8u);
  ASSERT_EQ(b.size(), 8u);
  for (int step = 1; step <= 6; ++step) {
    const nlohmann::json &x = a.at(step), &y = b.at(step);
    const double loss = x.at("loss").get<double>();
    EXPECT_NEAR(y.at("loss").get<double>(), loss, 2e-5 * loss) << "step " << step;
    for (const auto& [term, v] : x.at("terms").items())
      EXPECT_NEAR(y.at("terms").at(term).get<double>(), v.get<double>(),
                  2e-5 * std::abs(v.get<double>()) + 1e-7)
          << term << " at step " << step;
  }
  // The mesh stage (MeshIK on an untrained mesh) amplifies float rounding, as a change of thread
  // count does: the first mesh step's loss agrees to a few percent.
  EXPECT_NEAR(b.at(7).at("loss").get<double>(), a.at(7).at("loss").get<double>(),
              0.05 * a.at(7).at("loss").get<double>());
  EXPECT_TRUE(std::filesystem::exists(dir / "two" / "weights.pt"));
}

// A rank killed mid-run stops the other with a message naming the rank and --resume, within
// seconds; a stopped (hung) rank makes the other time out; the run then resumes from its last
// checkpoint.
TEST(ScaleOut, ALostRankStopsTheOthersAndTheRunResumes) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  std::ofstream(dir / "long.json") << R"({"net": {"num_points": 128, "point_tokens": 16,
    "channels": [16, 24], "grid_m": [0.15], "neighbours": 8, "token_dim": 32},
    "prn_steps": 100000, "e2e_steps": 0, "prn_batch": 4, "e2e_batch": 2, "val_steps": 100000,
    "val_samples": 2, "log_steps": 1, "checkpoint_steps": 5, "threads": 1})";
  const auto run = dir / "run";
  for (const char* signal : {"KILL", "STOP"}) {
    const std::string common = fmt::format(
        "{} train --config {} --out {} --world-size 2 --master-port {} --dist-timeout 4 --quiet{}",
        kHmr, (dir / "long.json").string(), run.string(), freshPort(),
        std::string(signal) == "STOP" ? " --resume" : "");
    // Rank 1 is signalled once rank 0 has logged 20 more lines (about 17 steps).
    const std::string script = fmt::format(
        "{0} --rank 1 > {1}/r1.log 2>&1 & r1=$!; {0} --rank 0 > {1}/r0.log 2>&1 & r0=$!; "
        "start=$(cat {1}/run/train.log 2>/dev/null | wc -l); "
        "for i in $(seq 600); do n=$(cat {1}/run/train.log 2>/dev/null | wc -l); "
        "[ $((n - start)) -ge 20 ] && break; sleep 0.1; done; "
        "kill -{2} $r1; t=$(date +%s%N); wait $r0; s0=$?; "
        "echo \"status $s0 after $(( ($(date +%s%N) - t) / 1000000 )) ms\"; kill -9 $r1 "
        "2>/dev/null; wait $r1",
        common, dir.path().string(), signal);
    const Shell r = shell(script);
    const std::string log0 = read(dir / "r0.log");
    EXPECT_NE(r.output.find("status 1 after"), std::string::npos)
        << signal << ": " << r.output << log0;
    EXPECT_NE(log0.find("failed on rank 0 of 2"), std::string::npos) << signal << ": " << log0;
    EXPECT_NE(log0.find("--resume"), std::string::npos) << log0;
    const double after = 1e-3 * std::stod(r.output.substr(r.output.find("after") + 6));
    EXPECT_LT(after, 30) << signal << ": rank 0 took " << after << " s to give up";
    std::printf("  rank 1 %s: rank 0 stopped %.1f s later\n", signal, after);
  }
  // One process resumes the two ranks' run at their last checkpoint (a multiple of 5 steps) and
  // goes on from there.
  const Shell r = shell(fmt::format("{} train --config {} --out {} --resume --max-steps 1 --quiet",
                                    kHmr, (dir / "long.json").string(), run.string()));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto lines = logLines(run / "train.log");
  ASSERT_GE(lines.size(), 2u);
  const nlohmann::json& resumed = lines[lines.size() - 2];
  ASSERT_TRUE(resumed.contains("resumed")) << resumed.dump();
  EXPECT_EQ(resumed.at("resumed").get<int>() % 5, 0);
  EXPECT_GE(resumed.at("resumed").get<int>(), 20)
      << "the stopped round resumed the killed one's run";
  EXPECT_EQ(lines.back().at("step"), resumed.at("resumed").get<int>() + 1) << lines.back().dump();
}

// Three shards as three processes, merged, equal one run: every frame's result (less its
// timings) byte for byte, and the evaluation. A missing shard and a stale summary are named.
TEST(ScaleOut, ThreeShardsMergeToOneRun) {
  HMR_SKIP_WITHOUT_SHARED_MOTIONS();
  test::TempDir dir;
  const std::string seq = (dir / "seq").string(), a = (dir / "a").string(),
                    b = (dir / "b").string();
  Shell r = shell(
      fmt::format("{} synth scene --frames 7 --persons 3 --seed 31 --out {} --quiet", kHmr, seq));
  ASSERT_EQ(r.status, 0) << r.output;
  const std::string run = fmt::format("{} run {} --threads 1 --quiet --out ", kHmr, seq);
  r = shell(fmt::format(
      "{0}{1} --shard 0/3 & p0=$!; {0}{1} --shard 1/3 & p1=$!; {0}{1} --shard 2/3; s2=$?; "
      "wait $p0; s0=$?; wait $p1; s1=$?; echo \"status $s0 $s1 $s2\"",
      run, a));
  ASSERT_NE(r.output.find("status 0 0 0"), std::string::npos) << r.output;
  r = shell(run + b);
  ASSERT_EQ(r.status, 0) << r.output;
  r = shell(fmt::format("{} merge {}", kHmr, a));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("complete: every one of 7 frames done exactly once"), std::string::npos)
      << r.output;

  for (int i = 0; i < 7; ++i) {
    const std::string name = fmt::format("frame_{:06d}.json", i);
    EXPECT_EQ(withoutTimings(readJsonFile(dir / "a" / name)).dump(1),
              withoutTimings(readJsonFile(dir / "b" / name)).dump(1))
        << name;
  }
  // The shards split the sequence: hmr merge linked its tracks as the single run did.
  EXPECT_EQ(readJsonFile(dir / "a" / "tracks.json").dump(1),
            readJsonFile(dir / "b" / "tracks.json").dump(1));
  const nlohmann::json merged = readJsonFile(dir / "a" / "summary.json");
  const nlohmann::json single = readJsonFile(dir / "b" / "summary_0_of_1.json");
  EXPECT_EQ(merged.at("merged_from").size(), 3u);
  EXPECT_TRUE(merged.at("complete").get<bool>());
  for (const char* k : {"frames_total", "processed", "persons"})
    EXPECT_EQ(merged.at(k), single.at(k)) << k;
  const auto &me = merged.at("evaluation"), &se = single.at("evaluation");
  for (const char* k : {"frames", "truth_persons", "predictions", "false_positives", "eligible",
                        "found", "bodies", "bands"})
    EXPECT_EQ(me.at(k), se.at(k)) << k;
  for (const char* k : {"mpjpe_m", "pa_mpjpe_m", "mpvpe_m"})
    EXPECT_NEAR(me.at(k).get<double>(), se.at(k).get<double>(), 1e-12) << k;
  std::printf("  merged: %d bodies, MPJPE %.2f cm\n", me.at("bodies").get<int>(),
              100 * me.at("mpjpe_m").get<double>());

  // A missing shard: its frames named, exit 1.
  std::filesystem::rename(dir / "a" / "summary_1_of_3.json", dir / "s1.json");
  r = shell(fmt::format("{} merge {} --quiet", kHmr, a));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("2 of 7 frames missing"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("frame_000001"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("frame_000004"), std::string::npos) << r.output;
  EXPECT_FALSE(readJsonFile(dir / "a" / "summary.json").at("complete").get<bool>());
  std::filesystem::rename(dir / "s1.json", dir / "a" / "summary_1_of_3.json");
  // A stale summary of another shard count: the frames it also claims are named.
  r = shell(run + a + " --shard 1/2");
  ASSERT_EQ(r.status, 0) << r.output;
  r = shell(fmt::format("{} merge {} --quiet", kHmr, a));
  EXPECT_EQ(r.status, 1) << r.output;
  EXPECT_NE(r.output.find("3 done more than once"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("frame_000003 (summary_0_of_3.json, summary_1_of_2.json)"),
            std::string::npos)
      << r.output;
  // Not a run folder, a damaged summary.
  r = shell(fmt::format("{} merge {} --quiet", kHmr, seq));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("no shard summary"), std::string::npos) << r.output;
  test::writeText(dir / "a" / "summary_1_of_2.json",
                  "{\"format\": \"hmr-run-summary\", \"shard\": 1}");
  r = shell(fmt::format("{} merge {} --quiet", kHmr, a));
  EXPECT_EQ(r.status, 1);
  EXPECT_NE(r.output.find("summary_1_of_2.json"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace hmr
#endif
