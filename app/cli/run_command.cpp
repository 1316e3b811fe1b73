// hmr run INPUT --out DIR: find the people in every frame of a file, sequence or dataset folder
// and reconstruct their bodies; one result JSON per frame (hmr/scene/batch.h).
#include <fmt/format.h>

#include <algorithm>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/scene/batch.h"
#include "hmr/scene/track_export.h"

namespace hmr::cli {
namespace {

struct RunArgs {
  std::filesystem::path input, out, model, pose_prior;
  std::filesystem::path weights, verifier;
  std::filesystem::path track_options;
  std::string shard = "0/1", find = "clusters", crop = "box", engine = "auto";
  std::vector<std::string> seeds;
  bool no_resume = false, no_keypoints = false, quiet = false, no_tracks = false,
       track_shape = false;
  int threads = 2;
  BatchOptions options;
};

std::pair<int, int> parseShard(const std::string& text) {
  const auto slash = text.find('/');
  try {
    if (slash != std::string::npos) {
      std::size_t a = 0, b = 0;
      const int i = std::stoi(text.substr(0, slash), &a);
      const int n = std::stoi(text.substr(slash + 1), &b);
      if (a == slash && b == text.size() - slash - 1) {
        if (n < 1 || i < 0 || i >= n)
          throw InputError(fmt::format("--shard {}: need 0 <= i < N", text));
        return {i, n};
      }
    }
  } catch (const std::invalid_argument&) {
  } catch (const std::out_of_range&) {
  }
  throw InputError(fmt::format("--shard '{}': expected i/N, e.g. 0/4 (0 <= i < N)", text));
}

Eigen::Vector3d parsePoint(const std::string& text) {
  Eigen::Vector3d p;
  char c1 = 0, c2 = 0;
  int used = 0;
  if (std::sscanf(text.c_str(), "%lf%c%lf%c%lf%n", &p.x(), &c1, &p.y(), &c2, &p.z(), &used) != 5 ||
      c1 != ',' || c2 != ',' || used != static_cast<int>(text.size()) || !p.allFinite())
    throw InputError(fmt::format("--seed '{}': expected x,y,z in metres (sensor frame)", text));
  return p;
}

void printSummary(const BatchSummary& s, const std::filesystem::path& out) {
  fmt::print(
      "{} ({}): {} frames, {} in this shard: {} processed, {} already done, {} failed; {} "
      "persons\n",
      out.string(), s.layout, s.frames_total, s.frames_in_shard, s.processed, s.skipped_existing,
      s.failed, s.persons);
  for (std::size_t i = 0; i < std::min<std::size_t>(s.failures.size(), 10); ++i)
    fmt::print("  skipped {}\n", s.failures[i]);
  if (s.failures.size() > 10)
    fmt::print("  ... and {} more (summary JSON)\n", s.failures.size() - 10);
  if (const std::vector<double> t = s.localizeMs(); !t.empty()) {
    fmt::print("  localisation per frame: median {:.1f} ms, max {:.1f} ms; total {:.1f} s\n",
               t[t.size() / 2], t.back(), s.seconds);
  }
  const BatchSummary::Tracking& tr = s.tracking;
  if (!tr.skipped.empty()) fmt::print("  tracks: not linked: {}\n", tr.skipped);
  if (tr.sequences > 0) {
    fmt::print("  tracks: {} in {} sequence{} ({:.2f} s; tracks.json)\n", tr.tracks, tr.sequences,
               tr.sequences == 1 ? "" : "s", tr.seconds);
  }
  const Evaluation& e = s.evaluation;
  if (e.frames == 0) return;
  fmt::print("  against the ground truth of {} frames ({} persons):\n", e.frames, e.truth_persons);
  // A band without a person to find has no recall ("n/a"), not 100%.
  const auto percent = [](int found, int of) {
    return of > 0 ? fmt::format("{:5.1f}%", 100.0 * found / of) : std::string("  n/a ");
  };
  for (const auto& b : e.bands) {
    fmt::print("    {:>4.0f}-{:<4.0f} m  recall {}  ({} of {} persons with enough points)\n",
               b.from_m, b.to_m, percent(b.found, b.persons), b.found, b.persons);
  }
  fmt::print(
      "    all        recall {}  ({} of {}); false positives {:.2f} per frame ({} of {} "
      "detections)\n",
      percent(e.found(), e.eligible()), e.found(), e.eligible(),
      static_cast<double>(e.false_positives) / e.frames, e.false_positives, e.predictions);
  if (e.bodies > 0) {
    fmt::print(
        "    bodies     MPJPE {:.1f} cm, PA-MPJPE {:.1f} cm, MPVPE {:.1f} cm over {} matched "
        "persons\n",
        100 * e.mpjpe_m, 100 * e.pa_mpjpe_m, 100 * e.mpvpe_m, e.bodies);
  }
  if (!tr.evaluated) return;
  const TrackEvaluation &t = tr.tracked, &pf = tr.per_frame;
  fmt::print(
      "    tracks     {} true, {} found; ID switches {} ({:.2f} per 100 person-frames), "
      "fragmentations {}; MOTA {:.1f}%, IDF1 {:.1f}%\n",
      t.truth_tracks, t.predicted_tracks, t.id_switches,
      t.truth > 0 ? 100.0 * t.id_switches / t.truth : 0.0, t.fragmentations, 100 * t.mota(),
      100 * t.idf1());
  fmt::print(
      "    sequences  per frame: MPJPE {:.2f} cm, PA-MPJPE {:.2f} cm, MPVPE {:.2f} cm, MPERE "
      "{:.3f}, accel {:.1f} mm/frame^2; tracked: MPJPE {:.2f} cm, PA-MPJPE {:.2f} cm, MPVPE "
      "{:.2f} cm, MPERE {:.3f}, accel {:.1f} mm/frame^2 ({} bodies; the truth's own "
      "acceleration {:.1f} mm/frame^2)\n",
      100 * pf.mpjpe_m, 100 * pf.pa_mpjpe_m, 100 * pf.mpvpe_m, pf.mpere, pf.accel_error_mm,
      100 * t.mpjpe_m, 100 * t.pa_mpjpe_m, 100 * t.mpvpe_m, t.mpere, t.accel_error_mm, t.bodies,
      t.true_accel_mm);
}

}  // namespace

BatchSummary runScene(const std::filesystem::path& input, const std::filesystem::path& out,
                      const std::filesystem::path& model_path,
                      const std::filesystem::path& prior_path, const BatchOptions& options,
                      bool quiet, int threads, const FrameCallback& on_frame,
                      const std::filesystem::path& weights,
                      const std::filesystem::path& verifier_path) {
  const std::filesystem::path path = resolveModelPath(model_path);
  const std::optional<PersonVerifier> verifier = loadVerifier(verifier_path);
  const BodyModel model = loadBodyModel(path);
  const PosePrior prior = PosePrior::load(resolvePosePriorPath(prior_path));
  const BodyNetwork network = loadNetwork(options.pipeline.engine, path, weights);
  Executor pool(threads);
  fmt::print("engine: {} ({} worker thread{})\n", engineName(options.pipeline.engine),
             pool.threads(), pool.threads() == 1 ? "" : "s");
  ProgressBar bar(!quiet);
  const BatchSummary s = runBatch(input, out, model, path.filename().string(), &prior, options,
                                  Control{&pool, nullptr, bar.callback()}, on_frame, network,
                                  verifier ? &*verifier : nullptr);
  bar.finish();
  printSummary(s, out);
  return s;
}

void addRunCommand(CLI::App& app) {
  auto a = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Find and reconstruct the people in a frame, a sequence folder or a dataset");
  cmd->add_option("input", a->input, "A frame file, a folder of frames, or a dataset folder")
      ->required();
  cmd->add_option("--out", a->out, "Folder for the per-frame result JSON files")->required();
  cmd->add_option("--shard", a->shard,
                  "Process shard i of N (frames i, i+N, ...; `hmr merge` "
                  "checks and adds up the shards)")
      ->capture_default_str();
  cmd->add_option("--shard-by", a->options.shard_by,
                  "frame (frames i, i+N, ...) or sequence (whole sequences: a frame's sequence "
                  "is its id up to the last '/')")
      ->check(CLI::IsMember({"frame", "sequence"}))
      ->capture_default_str();
  cmd->add_flag("--no-resume", a->no_resume, "Redo frames whose result already exists");
  cmd->add_option("--find", a->find,
                  "How people are found: clusters (ground removal + clustering), boxes (the "
                  "frame's label boxes), seeds (--seed points)")
      ->check(CLI::IsMember({"clusters", "boxes", "seeds"}))
      ->capture_default_str();
  cmd->add_option("--seed", a->seeds,
                  "A point on a person, x,y,z in the sensor frame (repeatable)");
  cmd->add_option("--crop", a->crop, "box (box + 0.2 m) or cube (2 m around the centre)")
      ->check(CLI::IsMember({"box", "cube"}))
      ->capture_default_str();
  addEngineOptions(cmd, a->engine, a->weights);
  cmd->add_option("--min-person-score", a->options.pipeline.min_person_score,
                  "Drop found candidates whose person score (0-1: the verifier's, times the "
                  "fit's evidence) is below this; 0 keeps all")
      ->capture_default_str();
  cmd->add_option("--min-person-points", a->options.pipeline.min_person_points,
                  "Found clusters with fewer points are candidates, not persons (too sparse to "
                  "judge; listed under \"candidates\" in the result)")
      ->capture_default_str();
  cmd->add_option("--eval-min-points", a->options.eval_min_points,
                  "Against annotations: persons with this many points or more count for recall")
      ->capture_default_str();
  cmd->add_option("--verifier", a->verifier,
                  "Person verifier JSON (default resources/person_verifier.json; $HMR_VERIFIER); "
                  "none: score by the fit alone");
  cmd->add_flag("--no-keypoints", a->no_keypoints, "Ignore keypoints that come with the dataset");
  cmd->add_flag("--temporal", a->options.track.temporal,
                "Sequences: refine each track over time (its bodies' joints and meshes smoothed, "
                "bodies facing against their walking direction turned round, then each body "
                "fitted to its points, each frame read again; settings: --track-options)");
  cmd->add_option("--track-options", a->track_options,
                  "Sequences: a JSON file of track options (hmr/scene/track.h: gate_m, max_misses, "
                  "pose_smoothing, path_smoothing, ...); the flags here override it");
  cmd->add_flag("--no-tracks", a->no_tracks,
                "Sequences: leave every frame on its own (no track ids, no tracks.json)");
  cmd->add_flag("--split-pairs", a->options.pipeline.localize.split_pairs,
                "Cut a cluster too long for one person but as tall as one in two, and judge "
                "each half (two people side by side; off by default)");
  cmd->add_flag("--track-shape", a->track_shape,
                "Sequences: one shape per track (the median of its frames' betas) instead of each "
                "frame's own");
  cmd->add_option("--heading-starts", a->options.pipeline.heading_starts,
                  "Starting headings of a points-only fit")
      ->capture_default_str();
  cmd->add_option("--threads", a->threads, "Worker threads")
      ->check(CLI::Range(1, 256))
      ->capture_default_str();
  cmd->add_option("--max-points", a->options.read.max_points, "Refuse frames with more points")
      ->capture_default_str();
  cmd->add_option("--model", a->model, "SMPL-layout .npz (default: the built OpenBody model)");
  cmd->add_option("--pose-prior", a->pose_prior, "Pose prior .npz (default: resources/)");
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  cmd->callback([a] {
    std::tie(a->options.shard, a->options.shards) = parseShard(a->shard);
    a->options.pipeline.engine = resolveEngine(a->engine, a->weights);
    a->options.resume = !a->no_resume;
    if (!a->track_options.empty()) {
      const bool temporal = a->options.track.temporal;
      a->options.track =
          trackOptionsFromJson(readJsonFile(a->track_options), a->track_options.string());
      a->options.track.temporal = a->options.track.temporal || temporal;
    }
    a->options.track.enabled = !a->no_tracks;
    if (a->track_shape) a->options.track.shape = true;
    if (a->no_tracks && a->options.track.temporal)
      throw InputError("--temporal needs tracks (drop --no-tracks)");
    a->options.pipeline.use_keypoints = !a->no_keypoints;
    a->options.pipeline.localize.cube_crop = a->crop == "cube";
    a->options.pipeline.finder = a->find == "boxes"   ? PersonFinder::kBoxes
                                 : a->find == "seeds" ? PersonFinder::kSeeds
                                                      : PersonFinder::kClusters;
    for (const auto& s : a->seeds) a->options.pipeline.seeds.push_back(parsePoint(s));
    if (!a->seeds.empty() && a->find != "seeds") throw InputError("--seed needs --find seeds");
    if (a->find == "seeds" && a->seeds.empty())
      throw InputError("--find seeds needs at least one --seed x,y,z");
    requireValidOptions(a->options.Check(), {{"shard", "--shard"},
                                             {"shards", "--shard"},
                                             {"pipeline.seeds", "--seed"},
                                             {"pipeline.heading_starts", "--heading-starts"},
                                             {"pipeline.min_person_score", "--min-person-score"},
                                             {"pipeline.min_person_points", "--min-person-points"},
                                             {"eval_min_points", "--eval-min-points"},
                                             {"read.max_points", "--max-points"}});
    const BatchSummary s = runScene(a->input, a->out, a->model, a->pose_prior, a->options, a->quiet,
                                    a->threads, {}, a->weights, a->verifier);
    if (s.failed > 0 && s.processed + s.skipped_existing == 0)
      throw InputError(fmt::format("no frame of {} could be processed", a->input.string()));
  });
}

void addMergeCommand(CLI::App& app) {
  auto dir = std::make_shared<std::filesystem::path>();
  auto out = std::make_shared<std::filesystem::path>();
  auto quiet = std::make_shared<bool>(false);
  auto model_path = std::make_shared<std::filesystem::path>();
  auto prior_path = std::make_shared<std::filesystem::path>();
  CLI::App* cmd = app.add_subcommand(
      "merge",
      "Check that the shards of an `hmr run --shard i/N` cover every frame once and "
      "merge their summaries");
  cmd->add_option("dir", *dir, "The --out folder the shards wrote to")->required();
  cmd->add_option("--out", *out, "Merged summary JSON (default DIR/summary.json)");
  cmd->add_flag("--quiet", *quiet, "Only the verdict line");
  cmd->add_option("--model", *model_path,
                  "Body model for the track stage of shards that split sequences (default: the "
                  "built OpenBody model)");
  cmd->add_option("--pose-prior", *prior_path,
                  "Pose prior .npz for that stage's fit to the points (default: resources/)");
  cmd->callback([=] {
    MergedRun run = mergeBatchSummaries(*dir);
    // Shards that split sequences left the track stage to the merge.
    if (run.complete() && !run.summary.tracking.skipped.empty() &&
        run.summary.tracking.options.enabled) {
      const BodyModel model = loadBodyModel(resolveModelPath(*model_path));
      const PosePrior prior = PosePrior::load(resolvePosePriorPath(*prior_path));
      trackMergedRun(*dir, run, model, &prior);
    } else if (run.complete()) {
      mergeShardTracks(*dir, run);  // shards that dealt whole sequences tracked their own
    }
    const std::filesystem::path file = out->empty() ? *dir / "summary.json" : *out;
    writeJsonFile(file, mergedRunToJson(run));
    const BatchSummary& s = run.summary;
    if (!*quiet) {
      fmt::print("{} shard summaries; ", run.parts.size());
      printSummary(s, *dir);
    }
    const auto list = [](const std::vector<std::string>& v) {
      std::string text;
      for (std::size_t i = 0; i < std::min<std::size_t>(v.size(), 20); ++i) text += "\n  " + v[i];
      if (v.size() > 20)
        text += fmt::format("\n  ... and {} more ({})", v.size() - 20, "merged summary");
      return text;
    };
    if (!run.complete())
      throw InputError(fmt::format(
          "{}: incomplete: {} of {} frames missing, {} done more than once (merged summary "
          "{}){}{}{}{}",
          dir->string(), run.missing.size(), s.frames_total, run.duplicated.size(), file.string(),
          run.missing.empty() ? "" : "\nmissing:", list(run.missing),
          run.duplicated.empty() ? "" : "\ndone more than once (remove the stale summaries):",
          list(run.duplicated)));
    fmt::print("{}: complete: every one of {} frames done exactly once; merged summary {}\n",
               dir->string(), s.frames_total, file.string());
  });
}

void addExportTracksCommand(CLI::App& app) {
  auto results = std::make_shared<std::filesystem::path>();
  auto out = std::make_shared<std::filesystem::path>();
  auto model_path = std::make_shared<std::filesystem::path>();
  auto framerate = std::make_shared<double>(10);
  CLI::App* cmd = app.add_subcommand(
      "export-tracks",
      "Each track of an `hmr run` on a sequence as motion files: an AMASS-layout .npz and a .bvh");
  cmd->add_option("results", *results, "The --out folder of hmr run (with tracks.json)")
      ->required();
  cmd->add_option("--out", *out, "Folder for <sequence>track_<id>.npz and .bvh")->required();
  cmd->add_option("--framerate", *framerate, "Frames per second of the sequence")
      ->check(CLI::Range(0.1, 1000.0))
      ->capture_default_str();
  cmd->add_option("--model", *model_path,
                  "Body model for the BVH skeleton (default: the built OpenBody model)");
  cmd->callback([=] {
    const std::vector<TrackMotion> motions = readTrackMotions(*results, *framerate);
    const BodyModel model = loadBodyModel(resolveModelPath(*model_path));
    createDirectories(*out);
    for (const TrackMotion& m : motions) writeTrackMotionFiles(*out, m, model);
    fmt::print("{} tracks from {} -> {} (.npz in the AMASS layout, .bvh)\n", motions.size(),
               results->string(), out->string());
  });
}

}  // namespace hmr::cli
