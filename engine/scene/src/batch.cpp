#include "hmr/scene/batch.h"

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <tuple>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/log.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"
#include "hmr/scene/frame_source.h"

namespace hmr {
namespace {

using Clock = std::chrono::steady_clock;

double seconds(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

}  // namespace

std::string BatchOptions::Check() const {
  return OptionCheck()
      .nested("pipeline", pipeline.Check())
      .nested("read", read.Check())
      .nested("track", track.Check())
      .require(shards >= 1, "shards", "be >= 1", shards)
      .require(shard >= 0 && shard < shards, "shard",
               fmt::format("lie in [0, shards) with shards = {}", shards), shard)
      .require(shard_by == "frame" || shard_by == "sequence", "shard_by", "be frame or sequence",
               shard_by)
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
          .add("shard_by", &B::shard_by)
          .add("resume", &B::resume)
          .add("eval_min_points", &B::eval_min_points)
          .add("eval_max_distance_m", &B::eval_max_distance_m)
          .addObject("track", &B::track, trackOptionsFields());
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

std::vector<double> BatchSummary::localizeMs() const {
  std::vector<double> t;
  for (const BatchFrameEntry& f : frame_log) {
    if (f.status == "processed") t.push_back(f.localize_ms);
  }
  std::sort(t.begin(), t.end());
  return t;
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

TruthMatch matchToTruth(const FrameResult& result, const std::vector<PersonAnnotation>& truth,
                        const BodyModel& model, double match_m,
                        const std::function<bool(std::size_t, std::size_t)>& prefer) {
  TruthMatch m;
  m.truth_bodies.resize(truth.size());
  for (std::size_t k = 0; k < truth.size(); ++k) {
    if (truth[k].params) {
      m.truth_bodies[k] = model.forward(*truth[k].params);
      m.truth_at.push_back(m.truth_bodies[k].joints.row(0).transpose());
    } else if (truth[k].box) {
      m.truth_at.push_back(truth[k].box->center);
    } else {
      m.truth_at.push_back(Eigen::Vector3d::Constant(1e9));
    }
  }
  // (not preferred, distance, person, annotation): preferred pairs first, then the closest.
  std::vector<std::tuple<bool, double, std::size_t, std::size_t>> pairs;
  for (std::size_t p = 0; p < result.persons.size(); ++p) {
    for (std::size_t t = 0; t < truth.size(); ++t) {
      const double d = (result.persons[p].box.center - m.truth_at[t]).head<2>().norm();
      if (d < match_m) pairs.emplace_back(!(prefer && prefer(t, p)), d, p, t);
    }
  }
  std::sort(pairs.begin(), pairs.end());
  m.truth_person.assign(truth.size(), -1);
  m.person_truth.assign(result.persons.size(), -1);
  for (const auto& [later, d, p, t] : pairs) {
    if (m.truth_person[t] >= 0 || m.person_truth[p] >= 0) continue;
    m.truth_person[t] = static_cast<int>(p);
    m.person_truth[p] = static_cast<int>(t);
  }
  return m;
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
  const TruthMatch match = matchToTruth(result, truth, model);
  const std::vector<Eigen::Vector3d>& at = match.truth_at;
  const std::vector<BodyOutput>& bodies = match.truth_bodies;
  const std::vector<int>&truth_match = match.truth_person, &pred_match = match.person_truth;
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
    bands.push_back(
        {{"from_m", b.from_m},
         {"to_m", b.to_m},
         {"persons", b.persons},
         {"found", b.found},
         {"recall", b.persons > 0 ? nlohmann::json(static_cast<double>(b.found) / b.persons)
                                  : nlohmann::json(nullptr)}});
  }
  const Evaluation& e = s.evaluation;
  nlohmann::json frames = nlohmann::json::array();
  for (const BatchFrameEntry& f : s.frame_log) {
    nlohmann::json j = {
        {"index", f.index}, {"id", f.id}, {"status", f.status}, {"persons", f.persons}};
    if (f.status == "processed") j["localize_ms"] = f.localize_ms;
    frames.push_back(std::move(j));
  }
  nlohmann::json out = {{"format", "hmr-run-summary"},
                        {"version", 1},
                        {"layout", s.layout},
                        {"input", s.input},
                        {"shard", s.shard},
                        {"shards", s.shards},
                        {"shard_by", s.shard_by},
                        {"frames_total", s.frames_total},
                        {"frames_in_shard", s.frames_in_shard},
                        {"processed", s.processed},
                        {"skipped_existing", s.skipped_existing},
                        {"failed", s.failed},
                        {"failures", s.failures},
                        {"persons", s.persons},
                        {"seconds", s.seconds},
                        {"termination", terminationName(s.termination)},
                        {"frames", frames}};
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
  const BatchSummary::Tracking& t = s.tracking;
  if (t.sequences > 0 || !t.skipped.empty()) {
    out["tracking"] = {{"sequences", t.sequences},
                       {"tracks", t.tracks},
                       {"seconds", t.seconds},
                       {"options", toJson(t.options)}};
    if (!t.skipped.empty()) out["tracking"]["skipped"] = t.skipped;
    if (t.evaluated) {
      out["tracking"]["per_frame"] = toJson(t.per_frame);
      out["tracking"]["tracked"] = toJson(t.tracked);
    }
  }
  return out;
}

namespace {

// Whether a frame's annotations can be evaluated against (a body or a box).
bool hasTruth(const std::vector<PersonAnnotation>& truth) {
  return std::any_of(truth.begin(), truth.end(),
                     [](const auto& a) { return a.params.has_value() || a.box.has_value(); });
}

// A frame kept for the track stage: its result as the result file holds it (no crops, no
// meshes: a fresh, a resumed and a merged run then give the stage the same input) and its
// annotations.
struct KeptFrame {
  FrameResult result;
  std::vector<PersonAnnotation> truth;
};

// The points of each person of a sequence's frames (`indices` into the source, results `seq`)
// for the temporal refinement's fit: kept results hold no crops, so each frame is read again
// and each person's box cropped as the engine crops a given box. A frame without a point file
// (a results folder alone) or one that cannot be read now gives no points: its bodies stay as
// the smoothing left them.
TrackPoints sequencePoints(const FrameSource& source, const std::vector<std::size_t>& indices,
                           const std::vector<FrameResult>& seq, const BatchOptions& options,
                           const PosePrior* prior) {
  TrackPoints out;
  out.prior = prior;
  out.fit = options.pipeline.fit;
  out.points.resize(seq.size());
  const LocalizeOptions& lo = options.pipeline.localize;
  for (std::size_t k = 0; k < seq.size(); ++k) {
    if (seq[k].persons.empty() || source.ref(indices[k]).cloud.empty()) continue;
    try {
      const Frame frame = source.read(indices[k], options.read);
      const Localization ground = removeGround(frame.cloud, lo);
      for (const PersonResult& p : seq[k].persons) {
        out.points[k].emplace_back();
        if (!p.reconstructed) continue;
        const PersonCandidate c = personInBox(frame.cloud, ground, p.box, lo);
        out.points[k].back() = makeCrop(frame.cloud, ground, c, lo).cloud.points;
      }
    } catch (const InputError& e) {
      logger().warn("track stage: {}; its bodies are smoothed but not fitted to their points",
                    e.what());
      out.points[k].clear();
    }
  }
  return out;
}

// The track stage over whole sequences of `kept` (input index -> frame): tracks linked, shapes
// and the temporal refinement applied (with the fit to the points where `source` can read the
// frames), evaluated where there is truth; each changed result handed to `write` (input index,
// result).
BatchSummary::Tracking trackKeptFrames(
    const std::vector<FrameRef>& frames, std::map<std::size_t, KeptFrame>& kept,
    const BodyModel& model, const BatchOptions& options,
    const std::function<void(std::size_t, const FrameResult&)>& write,
    const FrameSource* source = nullptr, const PosePrior* prior = nullptr,
    const Control& control = {}) {
  BatchSummary::Tracking tracking;
  tracking.options = options.track;
  const auto track_start = Clock::now();
  // Sequences in order of appearance, frames in input order.
  std::vector<std::string> names;
  std::map<std::string, std::vector<std::size_t>> by_sequence;
  for (const auto& [index, k] : kept) {
    const std::string s = sequenceOf(frames[index].id);
    if (by_sequence.count(s) == 0) names.push_back(s);
    by_sequence[s].push_back(index);
  }
  for (const std::string& name : names) {
    const std::vector<std::size_t>& indices = by_sequence[name];
    if (indices.size() < 2) continue;
    std::vector<FrameResult> seq;
    std::vector<std::vector<PersonAnnotation>> truth;
    bool has_truth = false;
    for (const std::size_t i : indices) {
      seq.push_back(std::move(kept[i].result));
      truth.push_back(std::move(kept[i].truth));
      has_truth = has_truth || !truth.back().empty();
    }
    TrackOptions link = options.track;
    link.shape = link.temporal = false;
    SequenceTracks st;
    st.sequence = name;
    st.tracks = trackSequence(seq, model, link);
    const TrackEvalOptions eo{options.eval_min_points, options.eval_max_distance_m, 0.6};
    if (has_truth) mergeTrackEvaluation(tracking.per_frame, evaluateTracks(seq, truth, model, eo));
    if (options.track.shape) applyTrackShape(seq, st.tracks, model);
    if (options.track.temporal) {
      if (source != nullptr && options.track.fit_joint_weight > 0) {
        const TrackPoints points = sequencePoints(*source, indices, seq, options, prior);
        refineTemporal(seq, st.tracks, model, options.track, &points, control);
      } else {
        refineTemporal(seq, st.tracks, model, options.track);
      }
    }
    if (has_truth) {
      mergeTrackEvaluation(tracking.tracked, evaluateTracks(seq, truth, model, eo));
      tracking.evaluated = true;
    }
    for (const Track& t : st.tracks) {
      std::vector<int> ids;
      for (std::size_t o = 0; o < t.frames.size(); ++o)
        ids.push_back(seq[t.frames[o]].persons[t.persons[o]].id);
      st.person_ids.push_back(std::move(ids));
    }
    for (std::size_t k = 0; k < indices.size(); ++k) {
      st.frame_ids.push_back(frames[indices[k]].id);
      write(indices[k], seq[k]);
    }
    ++tracking.sequences;
    tracking.tracks += static_cast<int>(st.tracks.size());
    tracking.tracks_by_sequence.push_back(std::move(st));
  }
  tracking.seconds = seconds(track_start);
  return tracking;
}

// The loop shared by both forms: with a results folder (the source's), earlier results are
// taken (options.resume) and new ones written there.
BatchSummary runFrames(const FrameSource& source, const BodyModel& model,
                       const std::string& model_name, const PosePrior* prior,
                       const BatchOptions& options, const Control& control,
                       const FrameCallback& on_frame, const BodyNetwork& network,
                       const PersonVerifier* verifier) {
  const std::vector<FrameRef>& frames = source.refs();
  const bool files = !source.resultsDir().empty();
  requireValid(options.Check(), "batch options");
  const auto start = Clock::now();
  BatchSummary summary;
  summary.frames_total = frames.size();
  summary.shard = options.shard;
  summary.shards = options.shards;
  summary.shard_by = options.shard_by;
  std::vector<std::size_t> mine;
  if (options.shard_by == "sequence") {
    std::map<std::string, std::size_t> sequences;  // sequence -> its number, by first appearance
    for (std::size_t i = 0; i < frames.size(); ++i) {
      const std::size_t slash = frames[i].id.rfind('/');
      const std::string seq =
          slash == std::string::npos ? std::string() : frames[i].id.substr(0, slash);
      const std::size_t k = sequences.emplace(seq, sequences.size()).first->second;
      if (k % static_cast<std::size_t>(options.shards) == static_cast<std::size_t>(options.shard))
        mine.push_back(i);
    }
  } else {
    for (std::size_t i = static_cast<std::size_t>(options.shard); i < frames.size();
         i += static_cast<std::size_t>(options.shards))
      mine.push_back(i);
  }
  summary.frames_in_shard = mine.size();
  summary.tracking.options = options.track;
  // The track stage needs whole sequences: every frame when sharded by sequence or unsharded.
  const bool track =
      options.track.enabled && (options.shards == 1 || options.shard_by == "sequence");
  if (options.track.enabled && !track)
    summary.tracking.skipped =
        "sharded by frame: a shard holds parts of sequences (use --shard-by sequence)";
  std::map<std::size_t, KeptFrame> kept;
  // Frames cancel through the same token; the batch's own progress is per frame.
  const Control inner = control.quiet();
  std::size_t done = 0;
  for (const std::size_t index : mine) {
    const FrameRef* ref = &frames[index];
    BatchFrameEntry entry{index, ref->id, "failed", 0, 0};
    if (control.report(Progress{done, mine.size(), "frames"})) {
      summary.termination = Termination::kCancelled;
      break;
    }
    try {
      std::optional<FrameResult> result =
          files && options.resume ? source.finishedResult(index) : std::nullopt;
      std::vector<PersonAnnotation> truth;
      std::optional<Frame> frame;
      if (result) {
        ++summary.skipped_existing;
        entry.status = "existing";
        truth = source.annotations(index);
      } else {
        const auto read_start = Clock::now();
        frame = source.read(index, options.read);
        const double read_ms = 1000 * seconds(read_start);
        result = processFrame(*frame, model, prior, options.pipeline, inner, network, verifier);
        result->id = ref->id;
        result->body_model = model_name;
        result->read_ms = read_ms;
        if (result->termination == Termination::kCancelled) {
          summary.termination = Termination::kCancelled;
          break;  // an incomplete frame is neither kept nor counted
        }
        if (files) {
          const std::filesystem::path file = source.resultFile(index);
          createDirectories(file.parent_path());
          writeJsonFile(file, frameResultToJson(*result));
        }
        ++summary.processed;
        entry.status = "processed";
        entry.localize_ms = result->localize_ms;
        truth = frame->persons;
      }
      summary.persons += result->persons.size();
      entry.persons = result->persons.size();
      const bool has_truth = hasTruth(truth);
      if (has_truth) evaluateFrame(*result, truth, model, options, summary.evaluation);
      if (on_frame) on_frame(FrameOutcome{*ref, *result, frame ? &*frame : nullptr, truth});
      if (track) {
        FrameResult slim = *result;
        for (PersonResult& p : slim.persons) {
          p.crop = {};
          p.vertices.resize(0, 3);
        }
        slim.is_ground.clear();
        slim.clusters.clear();
        kept.emplace(
            index, KeptFrame{std::move(slim), has_truth ? truth : std::vector<PersonAnnotation>{}});
      }
    } catch (const InputError& e) {
      ++summary.failed;
      summary.failures.push_back(fmt::format("{}: {}", ref->id, e.what()));
    }
    summary.frame_log.push_back(entry);
    ++done;
  }
  if (summary.termination != Termination::kCancelled)
    control.report(Progress{done, mine.size(), "frames"});
  if (track && summary.termination != Termination::kCancelled) {
    summary.tracking = trackKeptFrames(
        frames, kept, model, options,
        [&](std::size_t i, const FrameResult& r) {
          if (files) writeJsonFile(source.resultFile(i), frameResultToJson(r));
        },
        &source, prior, control);
  }
  summary.seconds = seconds(start);
  return summary;
}

}  // namespace

BatchSummary runBatch(const std::vector<FrameRef>& frames, const BodyModel& model,
                      const std::string& model_name, const PosePrior* prior,
                      const BatchOptions& options, const FrameCallback& on_frame,
                      const Control& control, const BodyNetwork& network,
                      const PersonVerifier* verifier) {
  return runFrames(FrameSource(frames, {}), model, model_name, prior, options, control, on_frame,
                   network, verifier);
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
  BatchSummary summary = runFrames(FrameSource(frames, out_dir), model, model_name, prior, options,
                                   control, on_frame, network, verifier);
  summary.layout = layout;
  summary.input = input.string();
  if (summary.tracking.sequences > 0) {
    writeJsonFile(out_dir / (options.shards == 1 ? std::string("tracks.json")
                                                 : fmt::format("tracks_{}_of_{}.json",
                                                               options.shard, options.shards)),
                  tracksToJson(summary.tracking.tracks_by_sequence));
  }
  writeJsonFile(out_dir / fmt::format("summary_{}_of_{}.json", options.shard, options.shards),
                batchSummaryToJson(summary));
  return summary;
}

BatchSummary batchSummaryFromJson(const nlohmann::json& j, const std::string& what) {
  BatchSummary s;
  try {
    if (!j.is_object() || j.value("format", "") != "hmr-run-summary")
      throw InputError(
          fmt::format("{}: not an hmr run summary (format 'hmr-run-summary' expected)", what));
    s.layout = j.value("layout", "");
    s.input = j.value("input", "");
    s.shard = j.at("shard").get<int>();
    s.shards = j.at("shards").get<int>();
    s.shard_by = j.value("shard_by", "frame");
    s.frames_total = j.at("frames_total").get<std::size_t>();
    s.frames_in_shard = j.at("frames_in_shard").get<std::size_t>();
    s.processed = j.at("processed").get<std::size_t>();
    s.skipped_existing = j.at("skipped_existing").get<std::size_t>();
    s.failed = j.at("failed").get<std::size_t>();
    s.failures = j.at("failures").get<std::vector<std::string>>();
    s.persons = j.at("persons").get<std::size_t>();
    s.seconds = j.at("seconds").get<double>();
    s.termination =
        j.at("termination") == "cancelled" ? Termination::kCancelled : Termination::kConverged;
    for (const auto& f : j.at("frames")) {
      BatchFrameEntry e;
      e.index = f.at("index").get<std::size_t>();
      e.id = f.at("id").get<std::string>();
      e.status = f.at("status").get<std::string>();
      e.persons = f.at("persons").get<std::size_t>();
      e.localize_ms = f.value("localize_ms", 0.0);
      if (e.status != "processed" && e.status != "existing" && e.status != "failed")
        throw InputError(
            fmt::format("{}: frames: status '{}' of frame '{}' (processed, existing "
                        "or failed expected)",
                        what, e.status, e.id));
      if (e.index >= s.frames_total)
        throw InputError(
            fmt::format("{}: frames: index {} of frame '{}' is not below frames_total {}", what,
                        e.index, e.id, s.frames_total));
      s.frame_log.push_back(std::move(e));
    }
    if (j.contains("tracking")) {
      const auto& v = j.at("tracking");
      s.tracking.sequences = v.at("sequences").get<int>();
      s.tracking.tracks = v.at("tracks").get<int>();
      s.tracking.skipped = v.value("skipped", "");
      if (v.contains("options"))
        s.tracking.options = trackOptionsFromJson(v.at("options"), what + ": tracking.options");
    }
    if (j.contains("evaluation")) {
      const auto& v = j.at("evaluation");
      Evaluation& e = s.evaluation;
      e.frames = v.at("frames").get<int>();
      e.truth_persons = v.at("truth_persons").get<int>();
      e.predictions = v.at("predictions").get<int>();
      e.false_positives = v.at("false_positives").get<int>();
      for (const auto& b : v.at("bands"))
        e.bands.push_back({b.at("from_m").get<double>(), b.at("to_m").get<double>(),
                           b.at("persons").get<int>(), b.at("found").get<int>()});
      e.bodies = v.at("bodies").get<int>();
      e.mpjpe_m = v.at("mpjpe_m").get<double>();
      e.pa_mpjpe_m = v.at("pa_mpjpe_m").get<double>();
      e.mpvpe_m = v.at("mpvpe_m").get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(
        fmt::format("{}: {} (written by an older hmr run? run the shard again)", what, e.what()));
  }
  return s;
}

void mergeEvaluation(Evaluation& into, const Evaluation& part) {
  if (part.frames == 0) return;
  if (into.frames == 0) {
    into = part;
    return;
  }
  into.frames += part.frames;
  into.truth_persons += part.truth_persons;
  into.predictions += part.predictions;
  into.false_positives += part.false_positives;
  if (into.bands.size() != part.bands.size())
    throw InputError("the shards were evaluated with other distance bands (eval_max_distance_m)");
  for (std::size_t b = 0; b < into.bands.size(); ++b) {
    into.bands[b].persons += part.bands[b].persons;
    into.bands[b].found += part.bands[b].found;
  }
  const double n = into.bodies + part.bodies;
  if (n > 0) {
    const auto mix = [&](double a, double b) { return (a * into.bodies + b * part.bodies) / n; };
    into.mpjpe_m = mix(into.mpjpe_m, part.mpjpe_m);
    into.pa_mpjpe_m = mix(into.pa_mpjpe_m, part.pa_mpjpe_m);
    into.mpvpe_m = mix(into.mpvpe_m, part.mpvpe_m);
  }
  into.bodies += part.bodies;
}

MergedRun mergeBatchSummaries(const std::filesystem::path& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec))
    throw InputError(fmt::format("{}: not a folder (the --out of hmr run)", dir.string()));
  MergedRun run;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("summary_", 0) == 0 && name.find("_of_") != std::string::npos &&
        entry.path().extension() == ".json")
      run.parts.push_back(entry.path());
  }
  std::sort(run.parts.begin(), run.parts.end());
  if (run.parts.empty())
    throw InputError(
        fmt::format("{}: no shard summary (summary_<i>_of_<N>.json) in it", dir.string()));
  BatchSummary& m = run.summary;
  // Per frame index: the summaries that did it, and its id where one names it.
  std::map<std::size_t, std::vector<std::string>> done;
  std::map<std::size_t, std::string> ids;
  std::string first_file;
  for (const auto& path : run.parts) {
    const BatchSummary s = batchSummaryFromJson(readJsonFile(path), path.string());
    const std::string file = path.filename().string();
    if (first_file.empty()) {
      first_file = file;
      m.layout = s.layout;
      m.input = s.input;
      m.frames_total = s.frames_total;
      m.shard_by = s.shard_by;
      m.tracking.skipped = s.tracking.skipped;
      m.tracking.options = s.tracking.options;
    } else if (s.frames_total != m.frames_total) {
      throw InputError(
          fmt::format("{}: {} frames in the input, {} has {}: the shards ran on "
                      "different inputs",
                      path.string(), s.frames_total, first_file, m.frames_total));
    }
    m.frames_in_shard += s.frames_in_shard;
    m.processed += s.processed;
    m.skipped_existing += s.skipped_existing;
    m.failed += s.failed;
    m.persons += s.persons;
    m.seconds += s.seconds;
    run.wall_seconds = std::max(run.wall_seconds, s.seconds);
    m.failures.insert(m.failures.end(), s.failures.begin(), s.failures.end());
    if (s.termination == Termination::kCancelled) m.termination = Termination::kCancelled;
    mergeEvaluation(m.evaluation, s.evaluation);
    for (const BatchFrameEntry& f : s.frame_log) {
      ids[f.index] = f.id;
      if (f.status != "failed") done[f.index].push_back(file);
      m.frame_log.push_back(f);
    }
  }
  std::sort(m.frame_log.begin(), m.frame_log.end(),
            [](const auto& a, const auto& b) { return a.index < b.index; });
  // Frames no summary names: their ids from the input, when it can still be listed here.
  std::vector<FrameRef> listed;
  if (ids.size() < m.frames_total && !m.input.empty()) {
    try {
      listed = enumerateFrames(m.input);
    } catch (const std::exception&) {
      listed.clear();
    }
    if (listed.size() != m.frames_total) listed.clear();
  }
  for (std::size_t i = 0; i < m.frames_total; ++i) {
    const auto it = done.find(i);
    const std::string id = ids.count(i) != 0 ? ids[i]
                           : !listed.empty() ? listed[i].id
                                             : fmt::format("#{}", i);
    if (it == done.end()) {
      run.missing.push_back(id);
    } else if (it->second.size() > 1) {
      std::string files;
      for (const auto& f : it->second) files += (files.empty() ? "" : ", ") + f;
      run.duplicated.push_back(fmt::format("{} ({})", id, files));
    }
  }
  return run;
}

nlohmann::json mergedRunToJson(const MergedRun& run) {
  nlohmann::json j = batchSummaryToJson(run.summary);
  j.erase("shard");
  j.erase("shards");
  nlohmann::json parts = nlohmann::json::array();
  for (const auto& p : run.parts) parts.push_back(p.filename().string());
  j["merged_from"] = parts;
  j["wall_seconds"] = run.wall_seconds;
  j["complete"] = run.complete();
  j["missing"] = run.missing;
  j["duplicated"] = run.duplicated;
  if (const std::vector<double> t = run.summary.localizeMs(); !t.empty()) {
    j["localize_ms_median"] = t[t.size() / 2];
  }
  return j;
}

BatchSummary::Tracking trackMergedRun(const std::filesystem::path& dir, MergedRun& run,
                                      const BodyModel& model, const PosePrior* prior) {
  BatchSummary& m = run.summary;
  // The input's frames (for the annotations), else the ids the shards logged.
  std::vector<FrameRef> refs;
  if (!m.input.empty()) {
    try {
      refs = enumerateFrames(m.input);
    } catch (const std::exception&) {
      refs.clear();
    }
  }
  if (refs.size() != m.frames_total) {
    refs.assign(m.frames_total, FrameRef{});
    for (const BatchFrameEntry& f : m.frame_log) refs[f.index].id = f.id;
  }
  const FrameSource source(refs, dir);
  BatchOptions options;
  options.track = m.tracking.options;
  options.track.enabled = true;
  std::map<std::size_t, KeptFrame> kept;
  for (const BatchFrameEntry& f : m.frame_log) {
    if (f.status == "failed" || kept.count(f.index) != 0) continue;
    std::optional<FrameResult> r = source.result(f.index);
    if (!r) continue;
    std::vector<PersonAnnotation> truth;
    if (!refs[f.index].cloud.empty()) truth = source.annotations(f.index);
    const bool has_truth = hasTruth(truth);
    kept.emplace(f.index,
                 KeptFrame{std::move(*r), has_truth ? truth : std::vector<PersonAnnotation>{}});
  }
  BatchSummary::Tracking t = trackKeptFrames(
      refs, kept, model, options,
      [&](std::size_t i, const FrameResult& r) {
        writeJsonFile(source.resultFile(i), frameResultToJson(r));
      },
      &source, prior);
  if (t.sequences > 0) writeJsonFile(dir / "tracks.json", tracksToJson(t.tracks_by_sequence));
  m.tracking = t;
  return t;
}

std::size_t mergeShardTracks(const std::filesystem::path& dir, const MergedRun& run) {
  std::vector<std::filesystem::path> parts;
  for (const auto& summary : run.parts) {
    const std::string name = summary.filename().string();  // summary_<i>_of_<N>.json
    const std::filesystem::path tracks = dir / ("tracks_" + name.substr(8));
    std::error_code ec;
    if (name.rfind("summary_", 0) == 0 && std::filesystem::exists(tracks, ec))
      parts.push_back(tracks);
  }
  if (parts.empty()) return 0;
  std::vector<nlohmann::json> sequences;
  for (const auto& path : parts) {
    const nlohmann::json j = readJsonFile(path);
    if (!j.is_object() || j.value("format", "") != "hmr-tracks" || !j.contains("sequences") ||
        !j.at("sequences").is_array())
      throw InputError(fmt::format("{}: not a tracks file (format 'hmr-tracks' with 'sequences')",
                                   path.string()));
    for (const nlohmann::json& seq : j.at("sequences")) sequences.push_back(seq);
  }
  std::stable_sort(sequences.begin(), sequences.end(), [](const auto& a, const auto& b) {
    return a.value("sequence", "") < b.value("sequence", "");
  });
  writeJsonFile(dir / "tracks.json",
                {{"format", "hmr-tracks"}, {"version", 1}, {"sequences", sequences}});
  return sequences.size();
}

}  // namespace hmr
