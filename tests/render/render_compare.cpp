// One render regression check, run by ctest (tests/render/CMakeLists.txt):
//   render_compare BASELINE.png [--threshold T] [--fraction F] -- COMMAND ARGS...
// runs COMMAND ARGS --out BASELINE.actual.png with DISPLAY unset (headless) and compares the
// image with the baseline: a pixel differs when a channel differs by more than T (default 40);
// the check fails when more than F (default 0.005) of the pixels differ. On failure the actual
// image and a difference image (red: differing pixels) stay beside the baseline and their paths
// are printed; a missing baseline fails and is written from the actual image.
//   render_compare --expect-exit N --expect-message TEXT -- COMMAND ARGS...
// checks that COMMAND fails with status N and prints TEXT on one line of stderr (bad input).
// --keep-display leaves DISPLAY set (hmr-view's smoke test, run under xvfb-run).
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>
#include <vector>

#include "hmr/core/error.h"
#include "hmr/widgets/image.h"

namespace {

struct Run {
  int status = -1;
  std::string err;
};

bool keep_display = false;  // --keep-display: for the viewer's smoke test under xvfb-run

Run runCommand(std::vector<std::string> args) {
  const std::filesystem::path err_file =
      std::filesystem::temp_directory_path() / ("render_compare." + std::to_string(getpid()));
  const pid_t pid = fork();
  if (pid == 0) {
    if (!keep_display) unsetenv("DISPLAY");  // the renderer must not need X
    if (!freopen(err_file.c_str(), "w", stderr)) _exit(126);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  Run r;
  int status = 0;
  waitpid(pid, &status, 0);
  r.status = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  if (FILE* f = std::fopen(err_file.c_str(), "r")) {
    char buf[4096];
    std::size_t n = 0;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) r.err.append(buf, n);
    std::fclose(f);
  }
  std::filesystem::remove(err_file);
  return r;
}

}  // namespace

int main(int argc, char** argv) {
  std::string baseline, expect_message;
  int threshold = 40, expect_exit = -1;
  double fraction = 0.005;
  std::vector<std::string> command;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--") {
      command.assign(argv + i + 1, argv + argc);
      break;
    }
    if (a == "--threshold" && i + 1 < argc)
      threshold = std::atoi(argv[++i]);
    else if (a == "--fraction" && i + 1 < argc)
      fraction = std::atof(argv[++i]);
    else if (a == "--keep-display")
      keep_display = true;
    else if (a == "--expect-exit" && i + 1 < argc)
      expect_exit = std::atoi(argv[++i]);
    else if (a == "--expect-message" && i + 1 < argc)
      expect_message = argv[++i];
    else
      baseline = a;
  }
  if (command.empty() || (baseline.empty() && expect_exit < 0)) {
    std::fprintf(stderr,
                 "usage: render_compare BASELINE.png [--threshold T] [--fraction F] -- CMD...\n"
                 "       render_compare --expect-exit N --expect-message TEXT -- CMD...\n");
    return 2;
  }
  if (expect_exit >= 0) {
    const Run r = runCommand(command);
    int lines = 0;
    for (char c : r.err) lines += c == '\n';
    std::printf("exit %d, stderr: %s", r.status, r.err.c_str());
    if (r.status != expect_exit) {
      std::printf("FAIL: expected exit status %d\n", expect_exit);
      return 1;
    }
    if (r.err.find(expect_message) == std::string::npos || lines != 1) {
      std::printf("FAIL: expected one line of stderr containing '%s'\n", expect_message.c_str());
      return 1;
    }
    return 0;
  }
  const std::filesystem::path base = baseline;
  const std::filesystem::path stem = base.parent_path() / base.stem();
  const std::filesystem::path actual = stem.string() + ".actual.png";
  const std::filesystem::path diff_path = stem.string() + ".diff.png";
  std::filesystem::remove(actual);
  std::filesystem::remove(diff_path);
  command.push_back("--out");
  command.push_back(actual.string());
  const Run r = runCommand(command);
  if (r.status != 0 || !std::filesystem::exists(actual)) {
    std::printf("FAIL: the command failed (status %d): %s\n", r.status, r.err.c_str());
    return 1;
  }
  try {
    const hmr::widgets::Image got = hmr::widgets::readPng(actual);
    if (!std::filesystem::exists(base)) {
      std::filesystem::copy_file(actual, base);
      std::filesystem::remove(actual);
      std::printf("FAIL: no baseline; wrote %s from this run: look at it, and commit it if right\n",
                  base.c_str());
      return 1;
    }
    const hmr::widgets::Image want = hmr::widgets::readPng(base);
    const hmr::widgets::ImageDiff d = hmr::widgets::compareImages(got, want, threshold);
    if (!d.same_size) {
      std::printf("FAIL: %s is %dx%d, the baseline %dx%d; actual image: %s\n", base.c_str(),
                  got.width, got.height, want.width, want.height, actual.c_str());
      return 1;
    }
    std::printf(
        "%s: %.3f%% of pixels differ by more than %d (allowed %.3f%%), mean difference %.2f\n",
        base.filename().c_str(), 100 * d.fraction_over, threshold, 100 * fraction, d.mean_abs);
    if (d.fraction_over > fraction) {
      hmr::widgets::writePng(diff_path, d.diff);
      std::printf("FAIL: images differ; actual: %s\n      difference: %s\n", actual.c_str(),
                  diff_path.c_str());
      return 1;
    }
    std::filesystem::remove(actual);
  } catch (const hmr::Error& e) {
    std::printf("FAIL: %s\n", e.what());
    return 1;
  }
  return 0;
}
