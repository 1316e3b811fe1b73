// Data-parallel training throughput: `hmr train` on resources/train_small.json's network (its
// PRN stage, batch 16) as 1 process and as 2 ranks on localhost (c10d Gloo), the whole machine
// each time (1 rank x 2 threads against 2 ranks x 1 thread). Reports the samples per second
// that rank 0 measured over its steps (start-up excluded) as the counter samples_per_s, and
// the seconds of those steps as the iteration time.
//
//   env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE ./build/bin/bench_train --benchmark_repetitions=3
#include <benchmark/benchmark.h>
#include <fmt/format.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

namespace {

std::string run(const std::string& command) {
  std::string out;
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return out;
  std::array<char, 4096> buf{};
  while (fgets(buf.data(), buf.size(), pipe) != nullptr) out += buf.data();
  pclose(pipe);
  return out;
}

void BM_TrainRanks(benchmark::State& state) {
  const int ranks = static_cast<int>(state.range(0)), threads = 2 / ranks;
  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / fmt::format("hmr_bench_train_{}", getpid());
  std::filesystem::create_directories(dir);
  {
    std::ifstream in(std::string(HMR_SOURCE_RESOURCES) + "/train_small.json");
    std::string config((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    config =
        std::regex_replace(config, std::regex("\"val_steps\": *[0-9]+"), "\"val_steps\": 100000");
    std::ofstream(dir / "config.json") << config;
  }
  static int port = 21000 + static_cast<int>(getpid() % 10000);
  for (auto _ : state) {
    std::filesystem::remove_all(dir / "out");
    const std::string common =
        fmt::format("{} train --config {} --out {} --max-steps 12 --threads {} --quiet", HMR_EXE,
                    (dir / "config.json").string(), (dir / "out").string(), threads);
    std::string out;
    if (ranks == 1) {
      out = run(common);
    } else {
      const std::string dist = fmt::format("{} --world-size 2 --master-port {}", common, port++);
      out = run(fmt::format("{0} --rank 1 > /dev/null 2>&1 & {0} --rank 0; wait", dist));
    }
    std::smatch m;
    if (!std::regex_search(out, m,
                           std::regex("in ([0-9.]+) s \\([0-9.]+ s/step, ([0-9.]+) samples/s"))) {
      state.SkipWithError(("hmr train failed: " + out).c_str());
      break;
    }
    state.SetIterationTime(std::stod(m[1]));
    state.counters["samples_per_s"] = std::stod(m[2]);
  }
  std::filesystem::remove_all(dir);
}
BENCHMARK(BM_TrainRanks)->Arg(1)->Arg(2)->UseManualTime()->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace

BENCHMARK_MAIN();
