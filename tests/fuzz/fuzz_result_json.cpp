// Result JSON of `hmr run` (read back when resuming and evaluating).
#include <nlohmann/json.hpp>

#include "fuzz_support.h"
#include "hmr/io/json_file.h"
#include "hmr/scene/pipeline.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto path = hmr::fuzz::writeScratch("result.json", data, size);
  hmr::fuzz::acceptBadInput([&] {
    const hmr::FrameResult r = hmr::frameResultFromJson(hmr::readJsonFile(path), "result.json");
    (void)hmr::frameResultToJson(r).dump();
  });
  return 0;
}
