#pragma once
// The frames of an input with their annotations and the results of a run beside them: the one
// place that reads a frame together with what the dataset says of it and what `hmr run` made of
// it. The CLI (hmr run, hmr render), the studio and hmr-view all read through it.
//  - The input: a frame file, a sequence folder or a dataset folder (enumerateFrames). A frame
//    file inside a dataset folder of a known layout keeps that layout's annotations (forFile).
//  - The results: a folder of `hmr run --out`, <id>.json per frame, or none.
//  - A frame without a result file has no result (nullopt); what that means is the caller's:
//    the studio and hmr render without --results run the engine, hmr run processes the frame,
//    hmr-view shows the points, hmr render --results refuses. A result file that does not parse
//    is an InputError naming the file (hmr run redoes such a frame: finishedResult).
#include <cstddef>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "hmr/frame/reader.h"
#include "hmr/scene/pipeline.h"

namespace hmr {

class FrameSource {
 public:
  FrameSource() = default;
  // InputError when the input lists no frame, or `results` is given and is not a folder.
  explicit FrameSource(const std::filesystem::path& input,
                       const std::filesystem::path& results = {});
  FrameSource(std::vector<FrameRef> frames, std::filesystem::path results);
  // One frame file (with its dataset's annotations when its folder has a known layout), or a
  // folder's frame `id` (the first frame when `id` is empty; InputError naming the first one
  // when there is no such frame).
  static FrameRef pick(const std::filesystem::path& input, const std::string& id = {});

  std::size_t size() const { return frames_.size(); }
  const std::vector<FrameRef>& refs() const { return frames_; }
  const FrameRef& ref(std::size_t i) const { return frames_.at(i); }
  std::optional<std::size_t> find(const std::string& id) const;
  const std::filesystem::path& resultsDir() const { return results_; }

  // The frame's points as read, with its annotations.
  Frame read(std::size_t i, const ReadOptions& options = {}) const;
  // Its annotations alone (no points read).
  std::vector<PersonAnnotation> annotations(std::size_t i) const;
  // results/<id>.json; empty without a results folder.
  std::filesystem::path resultFile(std::size_t i) const;
  bool hasResult(std::size_t i) const;
  // Its result, or none (see above); InputError naming the file when the file is damaged.
  std::optional<FrameResult> result(std::size_t i) const;
  // The same, none also for a damaged or older file (a batch run redoes those).
  std::optional<FrameResult> finishedResult(std::size_t i) const;

 private:
  std::vector<FrameRef> frames_;
  std::filesystem::path results_;
};

// One frame file's points with its annotations: FrameSource::pick, then read.
Frame readFrameWithAnnotations(const FrameRef& ref, const ReadOptions& options = {});

}  // namespace hmr
