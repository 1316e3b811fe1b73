// The bad-input corpus (tests/data/bad_inputs/, listed in manifest.json): truncated files,
// headers that lie, NaN/Inf, absurd counts, wrong types, empty files, for every parser. Each
// file must give its specific clear error (an hmr::InputError naming the file and containing
// the manifest's fragment) or, for NaN/Inf points, load with those points dropped and
// counted; never a crash or a hang. The fuzzers replay the same files (FuzzReplay.*).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <set>

#include "builtin_readers_env.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/bvh.h"
#include "hmr/sim/sensor.h"
#include "test_util.h"

namespace hmr {
namespace {

const std::filesystem::path kCorpus = std::filesystem::path(HMR_TEST_SOURCE) / "data/bad_inputs";

// Runs the parser for `kind` on the file; returns the number of points for frames.
std::size_t parse(const std::string& kind, const std::filesystem::path& file, Frame* frame) {
  if (kind == "frame") {
    *frame = ReaderRegistry::global().read(file);
    return frame->cloud.size();
  }
  if (kind == "mesh") return static_cast<std::size_t>(readMesh(file).vertices.rows());
  if (kind == "npz") return readNpz(file).size();
  if (kind == "bvh") return readBvh(file).frames.size();
  const nlohmann::json j = readJsonFile(file);
  if (kind == "pose") (void)bodyParamsFromJson(j, file.string());
  if (kind == "sensor") (void)sensorFromJson(j, file.string());
  if (kind == "keypoints") (void)KeypointSet::fromJson(j, file.string());
  if (kind == "result") (void)frameResultFromJson(j, file.string());
  return 0;
}

TEST(BadInputs, EveryCorpusFileGivesItsClearError) {
  const nlohmann::json manifest = readJsonFile(kCorpus / "manifest.json");
  ASSERT_GE(manifest.size(), 50u);
  std::set<std::string> listed;
  for (const auto& entry : manifest) {
    const std::string rel = entry.at("file");
    const std::string kind = entry.at("kind");
    const std::filesystem::path file = kCorpus / rel;
    listed.insert(rel);
    SCOPED_TRACE(rel);
    Frame frame;
    if (entry.contains("dropped")) {
      ASSERT_NO_THROW(parse(kind, file, &frame));
      EXPECT_EQ(frame.cloud.size(), entry.at("points").get<std::size_t>());
      EXPECT_EQ(frame.dropped_non_finite, entry.at("dropped").get<std::size_t>());
      continue;
    }
    const std::string fragment = entry.at("error");
    EXPECT_FALSE(fragment.empty()) << "the manifest must name the expected error";
    try {
      parse(kind, file, &frame);
      ADD_FAILURE() << "no error";
    } catch (const InputError& e) {
      const std::string message = e.what();
      EXPECT_NE(message.find(fragment), std::string::npos) << "message: " << message;
      EXPECT_NE(message.find(file.filename().string()), std::string::npos)
          << "the message must name the file: " << message;
    }
  }
  // Every corpus file is in the manifest.
  for (const auto& e : std::filesystem::recursive_directory_iterator(kCorpus)) {
    if (!e.is_regular_file() || e.path().filename() == "manifest.json") continue;
    EXPECT_TRUE(listed.count(std::filesystem::relative(e.path(), kCorpus).generic_string()))
        << e.path();
  }
}

}  // namespace
}  // namespace hmr
