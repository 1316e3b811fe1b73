#include "hmr/scene/batch.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <nlohmann/json.hpp>
#include <optional>
#include <tuple>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"

namespace hmr {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// A previous run's result for this frame, if it is complete (parses as a version-1 result).
std::optional<FrameResult> finishedResult(const std::filesystem::path& file) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(file, ec)) return std::nullopt;
  try {
    return frameResultFromJson(readJsonFile(file), file.string());
  } catch (const InputError&) {
    return std::nullopt;  // damaged or from another version: redo the frame
  }
}

}  // namespace

std::string BatchOptions::Check() const {
  return OptionCheck()
      .nested("pipeline", pipeline.Check())
      .nested("read", read.Check())
      .require(shards >= 1, "shards", "be >= 1", shards)
      .require(shard >= 0 && shard < shards, "shard",
               fmt::format("lie in [0, shards) with shards = {}", shards), shard)
      .require(eval_min_points >= 0, "eval_min_points", "be >= 0", eval_min_points)
      .require(eval_max_distance_m > 0, "eval_max_distance_m", "be > 0", eval_max_distance_m)
      .problem();
}

namespace {

const JsonFields<BatchOptions>& batchOptionsFields() {
  using B = BatchOptions;
  static const JsonFields<B> fields =
      JsonFields<B>()
          .addObject("pipeline", &B::pipeline, pipelineOptionsFields())
          .addObject("read", &B::read, readOptionsFields())
          .add("shard", &B::shard)
          .add("shards", &B::shards)
          .add("resume", &B::resume)
          .add("eval_min_points", &B::eval_min_points)
          .add("eval_max_distance_m", &B::eval_max_distance_m);
  return fields;
}

}  // namespace

nlohmann::json toJson(const BatchOptions& options) {
  nlohmann::json j;
  batchOptionsFields().write(options, j);
  return j;
}

BatchOptions batchOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(batchOptionsFields(), json, what);
}

int Evaluation::eligible() const {
  int n = 0;
  for (const auto& b : bands) n += b.persons;
  return n;
}

int Evaluation::found() const {
  int n = 0;
  for (const auto& b : bands) n += b.found;
  return n;
}

void evaluateFrame(const FrameResult& result, const std::vector<PersonAnnotation>& truth,
                   const BodyModel& model, const BatchOptions& options, Evaluation& eval) {
  if (eval.bands.empty()) {
    for (double d = 0; d < options.eval_max_distance_m; d += 10)
      eval.bands.push_back({d, std::min(d + 10, options.eval_max_distance_m), 0, 0});
  }
  ++eval.frames;
  eval.truth_persons += static_cast<int>(truth.size());
  eval.predictions += static_cast<int>(result.persons.size());
  // Where each true person is: the pelvis of its body, else its box centre.
  std::vector<Eigen::Vector3d> at;
  std::vector<BodyOutput> bodies(truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (truth[k].params) {
      bodies[k] = model.forward(*truth[k].params);
      at.push_back(bodies[k].joints.row(0).transpose());
    } else if (truth[k].box) {
      at.push_back(truth[k].box->center);
    } else {
      at.push_back(Eigen::Vector3d::Constant(1e9));
    }
  }
  // Greedy matching, closest pairs first.
  std::vector<std::tuple<double, std::size_t, std::size_t>> pairs;
  for (std::size_t p = 0; p < result.persons.size(); ++p) {
    for (std::size_t t = 0; t < truth.size(); ++t) {
      const double d = (result.persons[p].box.center - at[t]).head<2>().norm();
      if (d < 0.6) pairs.emplace_back(d, p, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  std::vector<int> truth_match(truth.size(), -1), pred_match(result.persons.size(), -1);
  for (const auto& [d, p, t] : pairs) {
    if (truth_match[t] >= 0 || pred_match[p] >= 0) continue;
    truth_match[t] = static_cast<int>(p);
    pred_match[p] = static_cast<int>(t);
  }
  for (const int m : pred_match) eval.false_positives += m < 0 ? 1 : 0;
  for (std::size_t t = 0; t < truth.size(); ++t) {
    const double dist = at[t].head<2>().norm();
    const bool enough = truth[t].num_points < 0 || truth[t].num_points >= options.eval_min_points;
    if (enough && dist <= options.eval_max_distance_m) {
      for (auto& b : eval.bands) {
        if (dist >= b.from_m &&
            dist < b.to_m + (b.to_m == options.eval_max_distance_m ? 1e-9 : 0)) {
          ++b.persons;
          b.found += truth_match[t] >= 0 ? 1 : 0;
        }
      }
    }
    if (truth_match[t] < 0 || !truth[t].params) continue;
    const PersonResult& p = result.persons[static_cast<std::size_t>(truth_match[t])];
    if (!p.reconstructed) continue;
    const BodyOutput fit = model.forward(p.params);
    const double n = ++eval.bodies;
    eval.mpjpe_m += (mpjpe(fit.joints, bodies[t].joints) - eval.mpjpe_m) / n;
    eval.pa_mpjpe_m += (paMpjpe(fit.joints, bodies[t].joints) - eval.pa_mpjpe_m) / n;
    eval.mpvpe_m += (mpvpe(fit.vertices, bodies[t].vertices) - eval.mpvpe_m) / n;
  }
}

nlohmann::json batchSummaryToJson(const BatchSummary& s) {
  nlohmann::json bands = nlohmann::json::array();
  for (const auto& b : s.evaluation.bands) {
    bands.push_back({{"from_m", b.from_m},
                     {"to_m", b.to_m},
                     {"persons", b.persons},
                     {"found", b.found},
                     {"recall", b.persons > 0 ? nlohmann::json(static_cast<double>(b.found) / b.persons)
                                                : nlohmann::json(nullptr)}});
  }
  const Evaluation& e = s.evaluation;
  nlohmann::json out = {{"format", "hmr-run-summary"},
                        {"version", 1},
                        {"layout", s.layout},
                        {"frames_total", s.frames_total},
                        {"frames_in_shard", s.frames_in_shard},
                        {"processed", s.processed},
                        {"skipped_existing", s.skipped_existing},
                        {"failed", s.failed},
                        {"failures", s.failures},
                        {"persons", s.persons},
                        {"seconds", s.seconds},
                        {"termination", terminationName(s.termination)}};
  if (e.frames > 0) {
    out["evaluation"] = {
        {"frames", e.frames},
        {"truth_persons", e.truth_persons},
        {"predictions", e.predictions},
        {"false_positives", e.false_positives},
        {"false_positives_per_frame", static_cast<double>(e.false_positives) / e.frames},
        {"eligible", e.eligible()},
        {"found", e.found()},
        {"recall", e.eligible() > 0 ? nlohmann::json(static_cast<double>(e.found()) / e.eligible())
                                     : nlohmann::json(nullptr)},
        {"bands", bands},
        {"bodies", e.bodies},
        {"mpjpe_m", e.mpjpe_m},
        {"pa_mpjpe_m", e.pa_mpjpe_m},
        {"mpvpe_m", e.mpvpe_m}};
  }
  return out;
}

namespace {

// The loop shared by both forms: `cached` gives an earlier run's result of a frame (or none),
// `store` keeps a new one.
BatchSummary runFrames(
    const std::vector<FrameRef>& frames, const BodyModel& model, const std::string& model_name,
    const PosePrior* prior, const BatchOptions& options, const Control& control,
    const std::function<std::optional<FrameResult>(const FrameRef&)>& cached,
    const std::function<void(const FrameRef&, const FrameResult&)>& store,
    const FrameCallback& on_frame, const BodyNetwork& network, const PersonVerifier* verifier) {
  requireValid(options.Check(), "batch options");
  const auto start = Clock::now();
  BatchSummary summary;
  summary.frames_total = frames.size();
  std::vector<const FrameRef*> mine;
  for (std::size_t i = static_cast<std::size_t>(options.shard); i < frames.size();
       i += static_cast<std::size_t>(options.shards))
    mine.push_back(&frames[i]);
  summary.frames_in_shard = mine.size();
  // Frames cancel through the same token; the batch's own progress is per frame.
  const Control inner = control.quiet();
  std::size_t done = 0;
  for (const FrameRef* ref : mine) {
    if (control.report(Progress{done, mine.size(), "frames"})) {
      summary.termination = Termination::kCancelled;
      break;
    }
    try {
      std::optional<FrameResult> result = cached ? cached(*ref) : std::nullopt;
      std::vector<PersonAnnotation> truth;
      std::optional<Frame> frame;
      if (result) {
        ++summary.skipped_existing;
        if (ref->annotate) {
          Frame annotations;
          ref->annotate(annotations);
          truth = annotations.persons;
        }
      } else {
        const auto read_start = Clock::now();
        frame = ReaderRegistry::global().read(ref->cloud, options.read);
        if (ref->annotate) ref->annotate(*frame);
        const double read_ms = 1000 * seconds(read_start);
        result = processFrame(*frame, model, prior, options.pipeline, inner, network, verifier);
        result->id = ref->id;
        result->body_model = model_name;
        result->read_ms = read_ms;
        if (result->termination == Termination::kCancelled) {
          summary.termination = Termination::kCancelled;
          break;  // an incomplete frame is neither kept nor counted
        }
        if (store) store(*ref, *result);
        ++summary.processed;
        summary.localize_ms.push_back(result->localize_ms);
        truth = frame->persons;
      }
      summary.persons += result->persons.size();
      const bool has_truth = std::any_of(truth.begin(), truth.end(), [](const auto& a) {
        return a.params.has_value() || a.box.has_value();
      });
      if (has_truth) evaluateFrame(*result, truth, model, options, summary.evaluation);
      if (on_frame) on_frame(FrameOutcome{*ref, *result, frame ? &*frame : nullptr, truth});
    } catch (const InputError& e) {
      ++summary.failed;
      summary.failures.push_back(fmt::format("{}: {}", ref->id, e.what()));
    }
    ++done;
  }
  if (summary.termination != Termination::kCancelled)
    control.report(Progress{done, mine.size(), "frames"});
  summary.seconds = seconds(start);
  return summary;
}

}  // namespace

BatchSummary runBatch(const std::vector<FrameRef>& frames, const BodyModel& model,
                      const std::string& model_name, const PosePrior* prior,
                      const BatchOptions& options, const FrameCallback& on_frame,
                      const Control& control, const BodyNetwork& network,
                      const PersonVerifier* verifier) {
  return runFrames(frames, model, model_name, prior, options, control, {}, {}, on_frame, network,
                   verifier);
}

BatchSummary runBatch(const std::filesystem::path& input, const std::filesystem::path& out_dir,
                      const BodyModel& model, const std::string& model_name, const PosePrior* prior,
                      const BatchOptions& options, const Control& control,
                      const FrameCallback& on_frame, const BodyNetwork& network,
                      const PersonVerifier* verifier) {
  requireValid(options.Check(), "batch options");
  std::string layout;
  const std::vector<FrameRef> frames = enumerateFrames(input, &layout);
  createDirectories(out_dir);
  const auto fileOf = [&](const FrameRef& ref) { return out_dir / (ref.id + ".json"); };
  BatchSummary summary = runFrames(
      frames, model, model_name, prior, options, control,
      [&](const FrameRef& ref) {
        return options.resume ? finishedResult(fileOf(ref)) : std::nullopt;
      },
      [&](const FrameRef& ref, const FrameResult& result) {
        createDirectories(fileOf(ref).parent_path());
        writeJsonFile(fileOf(ref), frameResultToJson(result));
      },
      on_frame, network, verifier);
  summary.layout = layout;
  writeJsonFile(out_dir / fmt::format("summary_{}_of_{}.json", options.shard, options.shards),
                batchSummaryToJson(summary));
  return summary;
}

}  // namespace hmr
