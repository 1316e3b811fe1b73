// hmr annotate-sim: the simulated annotator. A perfect user corrects the engine's bodies the way
// the studio does (the same Document::refit): for each person the worst of the 15 evaluation
// joints not corrected yet is moved to its true position and the body refitted, up to --steps
// times. Per step: MPJPE / MPVPE / MPERE, the joints not touched yet before and after, the
// share of persons made worse, and the refit times (drag and final).
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <map>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "document.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/progress.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/refit.h"
#include "network_body.h"
#include "session.h"

namespace hmr::cli {
namespace {

struct Case {
  studio::StudioPerson person;
  BodyParams truth;
};

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

double mean(const std::vector<double>& v) {
  double s = 0;
  for (const double x : v) s += x;
  return v.empty() ? 0 : s / static_cast<double>(v.size());
}

// Mean distance over the evaluation joints `which` (indices into kEvalJoints).
double jointError(const JointPositions& a, const JointPositions& b, const std::vector<int>& which) {
  double s = 0;
  for (const int e : which) {
    const int k = kEvalJoints[static_cast<std::size_t>(e)];
    s += (a.row(k) - b.row(k)).norm();
  }
  return which.empty() ? 0 : s / static_cast<double>(which.size());
}

// The evaluation joint (index into kEvalJoints) farthest from the truth among those not
// `touched` yet (-1: every one touched); its distance in `error`.
int worstUntouched(const JointPositions& got, const JointPositions& truth,
                   const std::vector<bool>& touched, double* error = nullptr) {
  int worst = -1;
  double worst_error = -1;
  for (std::size_t e = 0; e < kEvalJoints.size(); ++e) {
    const int k = kEvalJoints[e];
    const double d = (got.row(k) - truth.row(k)).norm();
    if (!touched[e] && d > worst_error) {
      worst_error = d;
      worst = static_cast<int>(e);
    }
  }
  if (error != nullptr) *error = worst_error;
  return worst;
}

struct Row {
  std::string name;
  std::vector<double> mpjpe, mpvpe, mpere, untouched_before, untouched_after, change, refit_ms,
      drag_ms;
  int other = 0;  // refits that chose another hypothesis (turned, mirrored, limbs swapped)
  nlohmann::json json() const {
    int worse = 0, worse_1cm = 0;
    for (const double c : change) {
      worse += c > 1e-4 ? 1 : 0;
      worse_1cm += c > 0.01 ? 1 : 0;
    }
    return {{"step", name},
            {"persons", mpjpe.size()},
            {"mpjpe_cm", 100 * mean(mpjpe)},
            {"mpjpe_median_cm", 100 * median(mpjpe)},
            {"mpvpe_cm", 100 * mean(mpvpe)},
            {"mpere", mean(mpere)},
            {"untouched_before_cm", 100 * mean(untouched_before)},
            {"untouched_after_cm", 100 * mean(untouched_after)},
            {"worse", worse},
            {"worse_by_1cm", worse_1cm},
            {"other_hypothesis", other},
            {"refit_ms_median", median(refit_ms)},
            {"refit_ms_p95", quantile(refit_ms, 0.95)},
            {"drag_ms_median", median(drag_ms)},
            {"drag_ms_p95", quantile(drag_ms, 0.95)}};
  }
};

// --tracks: every person-frame of a sequence brought under `target_m` MPJPE by the simulated
// annotator, once frame by frame and once along the tracks with propagation, through the
// studio's own Session (moveJoint, propagate, refits). A person-frame is corrected worst joint
// first (the 15 evaluation joints, each moved to its true position at most once there) until
// it is under the target or every joint is corrected ("unreached"); with propagation, each
// person-frame corrected here then propagates its corrections over the next `window` frames of
// its track before the annotator moves on (frames in time order): over the run of following
// frames still at or above the target, as a user reading the track's strip would.
struct SequenceCount {
  int person_frames = 0, above_before = 0, corrections = 0, propagations = 0, unreached = 0;
  double mpjpe_before = 0, mpjpe_after = 0, seconds = 0;
  nlohmann::json json() const {
    return {{"person_frames", person_frames},
            {"above_target_before", above_before},
            {"corrections", corrections},
            {"propagations", propagations},
            {"unreached", unreached},
            {"mpjpe_before_cm", 100 * mpjpe_before},
            {"mpjpe_after_cm", 100 * mpjpe_after},
            {"seconds", seconds}};
  }
};

SequenceCount annotateSequence(const std::shared_ptr<studio::Document>& doc, bool propagate,
                               double target_m, int window, ProgressBar& bar,
                               const std::string& what) {
  const auto start = std::chrono::steady_clock::now();
  std::vector<int> all(kEvalJoints.size());
  for (std::size_t e = 0; e < all.size(); ++e) all[e] = static_cast<int>(e);
  // The true joints of each person-frame the engine matched to a true person.
  std::map<std::pair<std::size_t, int>, JointPositions> truth;  // (frame, person id)
  for (std::size_t f = 0; f < doc->frameCount(); ++f) {
    bar.update({f, doc->frameCount(), what + ": frames"});
    if (!doc->isLoaded(f)) doc->install(f, doc->loadFrame(f));
    const studio::StudioFrame& frame = doc->frame(f);
    for (const studio::StudioPerson& p : frame.persons) {
      if (!p.result.reconstructed || p.result.annotation_id < 0) continue;
      for (const PersonAnnotation& t : frame.frame.persons)
        if (t.id == p.result.annotation_id && t.params)
          truth[{f, p.result.id}] = doc->model().forward(*t.params).joints;
    }
  }
  studio::Session session(doc);
  SequenceCount n;
  auto error = [&](const std::pair<std::size_t, int>& key) {
    const studio::StudioPerson* p = session.person({key.first, key.second});
    return jointError(p->result.joints, truth.at(key), all);
  };
  for (const auto& [key, t] : truth) {
    const double e = error(key);
    n.person_frames += 1;
    n.above_before += e >= target_m ? 1 : 0;
    n.mpjpe_before += e;
  }
  std::size_t done = 0;
  for (const auto& [key, t] : truth) {  // in frame order
    bar.update({done++, truth.size(), what});
    const studio::PersonKey k{key.first, key.second};
    std::vector<bool> fixed(kEvalJoints.size(), false);
    int here = 0;
    while (error(key) >= target_m) {
      const int worst = worstUntouched(session.person(k)->result.joints, t, fixed);
      if (worst < 0) {
        n.unreached += 1;
        break;
      }
      fixed[static_cast<std::size_t>(worst)] = true;
      const int j = kEvalJoints[static_cast<std::size_t>(worst)];
      session.moveJoint(k, j, t.row(j).transpose());
      session.waitIdle();
      n.corrections += 1;
      here += 1;
    }
    // As a user reading the track's strip: propagated over the run of following frames that
    // are still off (at most `window` frames), not over frames that are already right.
    const std::optional<studio::TrackInfo> track =
        propagate && here > 0 ? session.track(k) : std::nullopt;
    int run = 0;
    for (std::size_t i = 0; track && i < track->persons.size(); ++i) {
      const studio::PersonKey& q = track->persons[i];
      if (q.frame <= k.frame) continue;
      if (q.frame > k.frame + static_cast<std::size_t>(window)) break;
      const auto it = truth.find({q.frame, q.id});
      if (it == truth.end() || error(it->first) < target_m) break;
      run = static_cast<int>(q.frame - k.frame);
    }
    if (run > 0 && session.propagate(k, run) > 0) {
      session.waitIdle();
      n.propagations += 1;
    }
  }
  for (const auto& [key, t] : truth) n.mpjpe_after += error(key);
  if (n.person_frames > 0) {
    n.mpjpe_before /= n.person_frames;
    n.mpjpe_after /= n.person_frames;
  }
  n.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return n;
}

}  // namespace

void addAnnotateCommand(CLI::App& app) {
  struct Args {
    std::filesystem::path data, input, results, json, weights, model, prior, refit;
    std::string split = "val", engine = "auto";
    int count = 30, steps = 3, window = 20;
    double target_cm = 8;
    bool turned = false, quiet = false, verbose = false, tracks = false;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "annotate-sim",
      "The simulated annotator: a perfect user corrects the worst joint of each engine body and "
      "refits, as the studio does; errors, untouched joints and refit times per step");
  cmd->add_option("--data", a->data, "A person dataset (hmr synth persons --out)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--split", a->split, "With --data: train or val")->capture_default_str();
  cmd->add_option("--input", a->input,
                  "Or a generated scene or sequence (its frames hold the true bodies)")
      ->check(CLI::ExistingPath);
  cmd->add_option("--results", a->results,
                  "With --input: hmr run's results (none: the engine runs)")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--count", a->count, "At most this many persons")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd->add_option("--steps", a->steps, "Corrections per person")
      ->check(CLI::Range(1, 15))
      ->capture_default_str();
  addEngineOptions(cmd, a->engine, a->weights, "With --data or without --results: ");
  cmd->add_flag(
      "--turned", a->turned,
      "Start from the engine's bodies turned 180 degrees about the vertical (front/back flips)");
  cmd->add_flag("--tracks", a->tracks,
                "With --input (a sequence) and --results: bring every person-frame under "
                "--target-cm, frame by frame and along the tracks with the studio's propagation; "
                "corrections counted");
  cmd->add_option("--target-cm", a->target_cm, "With --tracks: the MPJPE every person-frame needs")
      ->check(CLI::Range(0.5, 100.0))
      ->capture_default_str();
  cmd->add_option("--propagate-frames", a->window,
                  "With --tracks: how far each correction is propagated at most (over the "
                  "following frames still off)")
      ->check(CLI::Range(1, 100000))
      ->capture_default_str();
  cmd->add_option("--json", a->json, "Write the table as JSON");
  cmd->add_option("--refit", a->refit,
                  "Refit options JSON (default: the studio's; keys of RefitOptions)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--model", a->model, "SMPL-layout .npz (default: the built OpenBody model)");
  cmd->add_option("--prior", a->prior, "Pose prior .npz");
  cmd->add_flag("--quiet", a->quiet, "No progress bar");
  cmd->add_flag("--verbose", a->verbose, "One line per person and correction");
  cmd->callback([a] {
    if (a->data.empty() == a->input.empty())
      throw InputError("annotate-sim: give --data or --input");
    if (a->split != "train" && a->split != "val")
      throw InputError(fmt::format("--split '{}': expected train or val", a->split));
    const std::filesystem::path model_path = resolveModelPath(a->model);
    auto model = std::make_shared<const BodyModel>(loadBodyModel(model_path));
    auto prior = std::make_shared<const PosePrior>(PosePrior::load(resolvePosePriorPath(a->prior)));
    studio::DocumentOptions options;
    if (!a->refit.empty())
      options.refit = refitOptionsFromJson(readJsonFile(a->refit), a->refit.string());
    options.pipeline.engine = resolveEngine(a->engine, a->weights);
    options.network = loadNetwork(options.pipeline.engine, model_path, a->weights);
    ProgressBar bar(!a->quiet);
    if (a->tracks) {
      if (a->input.empty() || a->results.empty())
        throw InputError("annotate-sim --tracks: give --input (a sequence) and --results");
      nlohmann::json out = {{"input", a->input.string()},
                            {"target_cm", a->target_cm},
                            {"propagate_frames", a->window}};
      std::map<std::string, SequenceCount> counts;
      for (const bool propagate : {false, true}) {
        auto d = std::make_shared<studio::Document>(model, prior, options);
        d->open(a->input, a->results);
        const std::string name = propagate ? "per track, propagated" : "per frame";
        counts[name] = annotateSequence(d, propagate, a->target_cm / 100, a->window, bar, name);
        out[propagate ? "per_track" : "per_frame"] = counts[name].json();
      }
      bar.finish();
      const SequenceCount &pf = counts["per frame"], &pt = counts["per track, propagated"];
      fmt::print("{} person-frames of {}, {} at or above {:.1f} cm MPJPE (engine: {:.2f} cm)\n",
                 pf.person_frames, a->input.string(), pf.above_before, a->target_cm,
                 100 * pf.mpjpe_before);
      fmt::print("{:<24} {:>12} {:>13} {:>10} {:>12} {:>8}\n", "annotator", "corrections",
                 "propagations", "unreached", "MPJPE after", "seconds");
      for (const auto& [name, c] : counts)
        fmt::print("{:<24} {:>12} {:>13} {:>10} {:>9.2f} cm {:>8.0f}\n", name, c.corrections,
                   c.propagations, c.unreached, 100 * c.mpjpe_after, c.seconds);
      const double ratio = pt.corrections > 0 ? static_cast<double>(pf.corrections) /
                                                    static_cast<double>(pt.corrections)
                                              : 0;
      fmt::print("per track with propagation: {:.2f}x fewer corrections\n", ratio);
      out["fewer_corrections"] = ratio;
      if (!a->json.empty()) writeJsonFile(a->json, out);
      return;
    }
    studio::Document doc(model, prior, options);

    // The persons and their true bodies.
    std::vector<Case> cases;
    const auto count = static_cast<std::size_t>(a->count);
    if (!a->data.empty()) {
      const PersonDataset data = PersonDataset::open(a->data);
      const std::size_t n = data.size(a->split);
      for (std::size_t i = 0; i < n && cases.size() < count; ++i) {
        bar.update({cases.size(), count, "engine"});
        const PersonSample s = data.get(a->split, i);
        if (s.points.size() < 10) continue;
        Crop crop;
        crop.cloud.points = s.points;
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (const auto& p : s.points) c += p.cast<double>();
        c /= static_cast<double>(s.points.size());
        crop.box.center = c;
        crop.distance = c.head<2>().norm();
        Case k;
        k.person.result = reconstructPerson(*model, prior.get(), crop, nullptr, nullptr,
                                            options.pipeline, {}, options.network);
        if (!k.person.result.reconstructed) continue;
        k.person.reference = k.person.result.params;
        k.truth = s.params;
        cases.push_back(std::move(k));
      }
    } else {
      doc.open(a->input, a->results);
      for (std::size_t i = 0; i < doc.frameCount() && cases.size() < count; ++i) {
        bar.update({cases.size(), count, "frames"});
        const studio::StudioFrame f = doc.loadFrame(i);
        for (const studio::StudioPerson& p : f.persons) {
          if (!p.result.reconstructed || p.result.annotation_id < 0 || cases.size() >= count)
            continue;
          for (const PersonAnnotation& t : f.frame.persons) {
            if (t.id == p.result.annotation_id && t.params) cases.push_back({p, *t.params});
          }
        }
      }
    }
    if (cases.empty()) throw InputError("annotate-sim: no engine body with a true body to compare");
    if (a->turned) {
      for (Case& k : cases) {
        k.person.reference = turnedAboutVertical(*model, k.person.reference, false);
        k.person.result.params = k.person.reference;
        const BodyOutput b = model->forward(k.person.reference);
        k.person.result.joints = b.joints;
        k.person.result.vertices = b.vertices;
      }
    }

    std::vector<Row> rows(static_cast<std::size_t>(a->steps) + 2);
    rows[0].name = a->turned ? "engine, turned" : "engine";
    rows[1].name = "refit, no change";
    for (int s = 1; s <= a->steps; ++s)
      rows[static_cast<std::size_t>(s) + 1].name = fmt::format("correction {}", s);
    const Faces3& faces = model->data().faces;
    std::vector<int> all(kEvalJoints.size());
    for (std::size_t e = 0; e < all.size(); ++e) all[e] = static_cast<int>(e);
    auto record = [&](Row& row, const PersonResult& r, const BodyOutput& truth,
                      double before_mpjpe) {
      const double j = jointError(r.joints, truth.joints, all);
      row.mpjpe.push_back(j);
      row.mpvpe.push_back(mpvpe(r.vertices, truth.vertices));
      row.mpere.push_back(mpere(r.vertices, truth.vertices, faces).value);
      row.change.push_back(j - before_mpjpe);
    };
    auto ms = [](auto since) {
      return 1000 * std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
    };
    for (std::size_t c = 0; c < cases.size(); ++c) {
      bar.update({c, cases.size(), "annotating"});
      studio::StudioPerson cur = cases[c].person;
      const BodyOutput truth = model->forward(cases[c].truth);
      const double engine_mpjpe = jointError(cur.result.joints, truth.joints, all);
      record(rows[0], cur.result, truth, engine_mpjpe);
      auto t0 = std::chrono::steady_clock::now();
      record(rows[1], doc.refit(cur, RefitMode::kFinal), truth, engine_mpjpe);
      rows[1].refit_ms.push_back(ms(t0));
      std::vector<bool> touched(kEvalJoints.size(), false);
      for (int s = 1; s <= a->steps; ++s) {
        Row& row = rows[static_cast<std::size_t>(s) + 1];
        double worst_error = -1;
        const int worst = worstUntouched(cur.result.joints, truth.joints, touched, &worst_error);
        touched[static_cast<std::size_t>(worst)] = true;
        std::vector<int> untouched;
        for (std::size_t e = 0; e < touched.size(); ++e) {
          if (!touched[e]) untouched.push_back(static_cast<int>(e));
        }
        const double before = jointError(cur.result.joints, truth.joints, all);
        const JointPositions joints_before = cur.result.joints;
        row.untouched_before.push_back(jointError(cur.result.joints, truth.joints, untouched));
        const int k = kEvalJoints[static_cast<std::size_t>(worst)];
        cur.keypoints.row(k) = truth.joints.row(k);
        cur.user_set[static_cast<std::size_t>(k)] = true;
        t0 = std::chrono::steady_clock::now();
        (void)doc.refit(cur, RefitMode::kDrag);  // what a drag to there shows meanwhile
        row.drag_ms.push_back(ms(t0));
        t0 = std::chrono::steady_clock::now();
        cur.result = doc.refit(cur, RefitMode::kFinal);
        row.refit_ms.push_back(ms(t0));
        const bool other = cur.result.fit.message.starts_with(kHypothesisPrefix);
        row.other += other ? 1 : 0;
        record(row, cur.result, truth, before);
        row.untouched_after.push_back(jointError(cur.result.joints, truth.joints, untouched));
        if (a->verbose) {
          int grew = 0;
          double most = -1;
          for (const int e : untouched) {
            const int q = kEvalJoints[static_cast<std::size_t>(e)];
            const double d = (cur.result.joints.row(q) - truth.joints.row(q)).norm() -
                             (joints_before.row(q) - truth.joints.row(q)).norm();
            if (d > most) {
              most = d;
              grew = q;
            }
          }
          fmt::print("  most worse: {} +{:.1f} cm (moved {:.1f} cm)\n",
                     kSmplJointNames[static_cast<std::size_t>(grew)], 100 * most,
                     100 * (cur.result.joints.row(grew) - joints_before.row(grew)).norm());
          fmt::print("  fit: {} iterations, cost {:.1f} -> {:.1f}, {}\n", cur.result.fit.iterations,
                     cur.result.fit.initial_cost, cur.result.fit.final_cost,
                     cur.result.fit.message);
          fmt::print(
              "person {:3} step {} {:<15} {:5.1f} cm off: MPJPE {:5.2f} -> {:5.2f}, untouched "
              "{:5.2f} -> {:5.2f}{}\n",
              c, s, kSmplJointNames[static_cast<std::size_t>(k)], 100 * worst_error, 100 * before,
              100 * row.mpjpe.back(), 100 * row.untouched_before.back(),
              100 * row.untouched_after.back(), other ? " (" + cur.result.fit.message + ")" : "");
        }
      }
    }
    bar.finish();

    fmt::print("{} persons ({}){}\n", cases.size(),
               a->data.empty() ? a->input.string() : a->data.string(),
               a->turned ? ", engine bodies turned 180 degrees" : "");
    fmt::print("{:<18} {:>8} {:>8} {:>8} {:>7} {:>17} {:>7} {:>9} {:>13} {:>13} {:>7}\n", "step",
               "MPJPE", "median", "MPVPE", "MPERE", "untouched cm", "worse", ">1 cm", "refit ms",
               "drag ms", "other");
    nlohmann::json out = {{"persons", cases.size()}, {"turned", a->turned}};
    for (const Row& r : rows) {
      const nlohmann::json j = r.json();
      out["steps"].push_back(j);
      fmt::print(
          "{:<18} {:>8.2f} {:>8.2f} {:>8.2f} {:>7.3f} {:>17} {:>7} {:>9} {:>13} {:>13} {:>7}\n",
          r.name, j["mpjpe_cm"].get<double>(), j["mpjpe_median_cm"].get<double>(),
          j["mpvpe_cm"].get<double>(), j["mpere"].get<double>(),
          r.untouched_before.empty()
              ? std::string("-")
              : fmt::format("{:.2f} -> {:.2f}", j["untouched_before_cm"].get<double>(),
                            j["untouched_after_cm"].get<double>()),
          r.name == rows[0].name ? std::string("-") : fmt::format("{}", j["worse"].get<int>()),
          r.name == rows[0].name ? std::string("-")
                                 : fmt::format("{}", j["worse_by_1cm"].get<int>()),
          r.refit_ms.empty()
              ? std::string("-")
              : fmt::format("{:.0f} (p95 {:.0f})", j["refit_ms_median"].get<double>(),
                            j["refit_ms_p95"].get<double>()),
          r.drag_ms.empty() ? std::string("-")
                            : fmt::format("{:.0f} (p95 {:.0f})", j["drag_ms_median"].get<double>(),
                                          j["drag_ms_p95"].get<double>()),
          r.other);
    }
    if (!a->json.empty()) writeJsonFile(a->json, out);
  });
}

}  // namespace hmr::cli
