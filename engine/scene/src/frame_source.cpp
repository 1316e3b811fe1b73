#include "hmr/scene/frame_source.h"

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {

FrameSource::FrameSource(const std::filesystem::path& input, const std::filesystem::path& results)
    : FrameSource(enumerateFrames(input), results) {}

FrameSource::FrameSource(std::vector<FrameRef> frames, std::filesystem::path results)
    : frames_(std::move(frames)), results_(std::move(results)) {
  std::error_code ec;
  if (!results_.empty() && !std::filesystem::is_directory(results_, ec))
    throw InputError(fmt::format("{}: not a results folder (hmr run --out)", results_.string()));
}

FrameRef FrameSource::pick(const std::filesystem::path& input, const std::string& id) {
  std::error_code ec;
  if (!std::filesystem::exists(input, ec))
    throw InputError(fmt::format("{}: no such file or folder", input.string()));
  if (std::filesystem::is_directory(input, ec)) {
    const std::vector<FrameRef> refs = enumerateFrames(input);
    if (id.empty()) return refs.front();
    for (const FrameRef& r : refs)
      if (r.id == id) return r;
    throw InputError(fmt::format("--frame {}: no such frame in {} (first: {})", id, input.string(),
                                 refs.front().id));
  }
  try {  // a file inside a dataset folder: take its annotations too
    for (const FrameRef& r : enumerateFrames(input.parent_path())) {
      if (std::filesystem::equivalent(r.cloud, input, ec)) return r;
    }
  } catch (const InputError&) {
  }
  return enumerateFrames(input).front();
}

std::optional<std::size_t> FrameSource::find(const std::string& id) const {
  for (std::size_t i = 0; i < frames_.size(); ++i)
    if (frames_[i].id == id) return i;
  return std::nullopt;
}

Frame readFrameWithAnnotations(const FrameRef& ref, const ReadOptions& options) {
  Frame frame = ReaderRegistry::global().read(ref.cloud, options);
  if (ref.annotate) ref.annotate(frame);
  return frame;
}

Frame FrameSource::read(std::size_t i, const ReadOptions& options) const {
  return readFrameWithAnnotations(ref(i), options);
}

std::vector<PersonAnnotation> FrameSource::annotations(std::size_t i) const {
  Frame frame;
  if (ref(i).annotate) ref(i).annotate(frame);
  return frame.persons;
}

std::filesystem::path FrameSource::resultFile(std::size_t i) const {
  return results_.empty() ? std::filesystem::path() : results_ / (ref(i).id + ".json");
}

bool FrameSource::hasResult(std::size_t i) const {
  std::error_code ec;
  return !results_.empty() && std::filesystem::is_regular_file(resultFile(i), ec);
}

std::optional<FrameResult> FrameSource::result(std::size_t i) const {
  if (!hasResult(i)) return std::nullopt;
  const std::filesystem::path file = resultFile(i);
  return frameResultFromJson(readJsonFile(file), file.string());
}

std::optional<FrameResult> FrameSource::finishedResult(std::size_t i) const {
  try {
    return result(i);
  } catch (const InputError&) {
    return std::nullopt;  // damaged or from another version: redo the frame
  }
}

}  // namespace hmr
