// Configuration JSON: sensor definitions, body parameters, keypoints (files read by the CLI),
// and the index of a synthetic person dataset.
#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "hmr/body/body_params.h"
#include "hmr/io/json_file.h"
#include "hmr/sim/sensor.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/fit.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hmr::fuzz::writeScratch("config.json", data, size);
  hmr::fuzz::writeScratch("persons/index.json", data, size);
  hmr::fuzz::acceptBadInput(
      [&] { (void)hmr::PersonDataset::open(hmr::fuzz::scratchDir() / "persons"); });
  nlohmann::json j;
  try {
    j = hmr::readJsonFile(path);
  } catch (const hmr::InputError&) {
    return 0;
  }
  hmr::fuzz::acceptBadInput([&] { (void)hmr::sensorFromJson(j, "sensor.json"); });
  hmr::fuzz::acceptBadInput([&] { (void)hmr::bodyParamsFromJson(j, "pose.json"); });
  hmr::fuzz::acceptBadInput([&] { (void)hmr::KeypointSet::fromJson(j, "keypoints.json"); });
  return 0;
}
