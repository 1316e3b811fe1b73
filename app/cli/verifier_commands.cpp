// hmr train-verifier and hmr eval-verifier: the person verifier (hmr/scene/verify.h) from
// generated street scenes, and its calibration and recall on scenes it never saw. Built into
// hmr-net, where libtorch trains the point network (HMR_POINT_NET); without the learned engine
// into hmr, with the logistic classifier alone.
#include <fmt/format.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/random.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"
#include "hmr/scene/verify.h"
#include "hmr/sim/synth.h"
#ifdef HMR_POINT_NET
#include "hmr/net/person_net.h"
#endif

namespace hmr::cli {
namespace {

constexpr int kNetPoints = 128;  // points the point network sees of a candidate

struct SceneArgs {
  std::filesystem::path motions, model;
  std::uint64_t seed = 1;
  int threads = 2;
  bool quiet = false;
  int scenes = 150, frames = 2, persons = 8;
  std::string sensors;
  double max_dropout = 0.5;
};

void addSceneOptions(CLI::App* cmd, SceneArgs& a) {
  cmd->add_option("--scenes", a.scenes, "Scenes to generate")->capture_default_str();
  cmd->add_option("--frames", a.frames, "Frames per scene")->capture_default_str();
  cmd->add_option("--persons", a.persons, "Persons per scene")->capture_default_str();
  cmd->add_option("--sensors", a.sensors,
                  "Sensors, taken in turn (comma-separated; `random` draws a new random sensor "
                  "for each scene, hmr/sim/sensor.h)")
      ->capture_default_str();
  cmd->add_option("--max-dropout", a.max_dropout,
                  "Each frame loses a random share of its points, up to this (real scans return "
                  "fewer points than the simulator)")
      ->capture_default_str();
  cmd->add_option("--seed", a.seed, "Random seed (scene s is drawn from mix(seed, s))")
      ->capture_default_str();
  cmd->add_option("--motions", a.motions,
                  "Folder of BVH clips (default: the shared CMU and MakeHuman clips)");
  cmd->add_option("--model", a.model, "SMPL-layout .npz (default: the built OpenBody model)");
  cmd->add_option("--threads", a.threads, "Worker threads")->capture_default_str();
  cmd->add_flag("--quiet", a.quiet, "No progress bar");
}

void checkSceneArgs(const SceneArgs& a) {
  if (a.scenes < 1) throw InputError("--scenes: at least 1");
  if (a.frames < 1 || a.persons < 1) throw InputError("--frames and --persons: at least 1");
  if (a.max_dropout < 0 || a.max_dropout >= 1) throw InputError("--max-dropout: in [0, 1)");
}

struct Candidate {
  VerifierFeatures features{};
  Eigen::MatrixXf points;  // personNetInput, kNetPoints x 3
  int label = 0;           // 1: a person (60% or more of its points are a person's)
  double distance = 0;
};

// The candidates of generated street scenes (people against trees, posts, bicycles, fences,
// facades, cars): scene s from seed mix(seed, s), sensor s % count (or a random one). A
// candidate that is 20-60% person (a person merged with clutter) is neither and left out.
std::vector<Candidate> drawCandidates(const SceneArgs& a, const BodyModel& model,
                                      const MotionLibrary& lib) {
  std::vector<std::string> names;
  for (std::size_t from = 0; from <= a.sensors.size();) {
    const std::size_t comma = std::min(a.sensors.find(',', from), a.sensors.size());
    names.push_back(a.sensors.substr(from, comma - from));
    if (names.back() != "random") (void)loadSensor(names.back());  // bad names fail up front
    from = comma + 1;
  }
  const std::filesystem::path tmp =
      std::filesystem::temp_directory_path() / fmt::format("hmr-verifier-{}", ::getpid());
  Executor pool(a.threads);
  std::vector<Candidate> out;
  ProgressBar bar(!a.quiet);
  for (int s = 0; s < a.scenes; ++s) {
    SceneSynthOptions so;
    so.persons = a.persons;
    so.frames = a.frames;
    so.seed = mixSeed(a.seed, static_cast<std::uint64_t>(s));
    so.clutter = SceneClutter::kStreet;
    const std::string& name = names[static_cast<std::size_t>(s) % names.size()];
    std::mt19937_64 sensor_rng(mixSeed(so.seed, 5));
    const SensorModel sensor = name == "random" ? randomSensor(sensor_rng) : loadSensor(name);
    std::filesystem::remove_all(tmp);
    writeScene(tmp, model, &lib, sensor, so, Control{&pool});
    std::mt19937_64 rng(mixSeed(so.seed, 3));
    for (int f = 0; f < so.frames; ++f) {
      const Frame frame = ReaderRegistry::global().read(tmp / fmt::format("frame_{:06d}.pcd", f));
      // Dropout: keep each point with probability 1 - d.
      const double d = uniformIn(rng, 0, a.max_dropout);
      PointCloud cloud;
      for (std::size_t i = 0; i < frame.cloud.size(); ++i) {
        if (uniformIn(rng, 0, 1) < d) continue;
        cloud.points.push_back(frame.cloud.points[i]);
        cloud.label.push_back(frame.cloud.label.empty() ? 0 : frame.cloud.label[i]);
      }
      const Localization loc = localizePersons(cloud);
      for (const PersonCandidate& c : loc.persons) {
        const auto people = std::count_if(c.indices.begin(), c.indices.end(), [&](int i) {
          return cloud.label[static_cast<std::size_t>(i)] > 0;
        });
        const double share = static_cast<double>(people) / static_cast<double>(c.indices.size());
        if (share > 0.2 && share < 0.6) continue;
        Candidate k;
        k.features = verifierFeatures(cloud, c);
        k.points = personNetInput(cloud, c, kNetPoints);
        k.label = share >= 0.6 ? 1 : 0;
        k.distance = c.distance;
        out.push_back(std::move(k));
      }
    }
    bar.update(
        Progress{static_cast<std::size_t>(s + 1), static_cast<std::size_t>(a.scenes), "scenes"});
  }
  bar.finish();
  std::filesystem::remove_all(tmp);
  return out;
}

// P(person) of a drawn candidate: the point network's when the verifier has one (and not
// `logistic_only`), else the logistic classifier's.
double scoreOf(const PersonVerifier& v, const Candidate& c, bool logistic_only) {
  return logistic_only || !v.learned() ? v.score(c.features) : v.score(c.features, c.points);
}

// Calibration (a reliability diagram in ten bins of P, and the expected calibration error) and
// the decision at `threshold` by distance band, printed and returned as JSON.
nlohmann::json report(const std::string& title, const std::vector<Candidate>& cs,
                      const std::vector<double>& p, double threshold) {
  constexpr int kBins = 10;
  std::array<int, kBins> n{}, persons{};
  std::array<double, kBins> sum{};
  for (std::size_t i = 0; i < cs.size(); ++i) {
    const int b = std::min(kBins - 1, static_cast<int>(p[i] * kBins));
    ++n[static_cast<std::size_t>(b)];
    persons[static_cast<std::size_t>(b)] += cs[i].label;
    sum[static_cast<std::size_t>(b)] += p[i];
  }
  double ece = 0;
  nlohmann::json bins = nlohmann::json::array();
  fmt::print(
      "{}: {} candidates ({} persons)\n  reliability: P(person) bin, candidates, mean P, "
      "share that are persons\n",
      title, cs.size(),
      std::count_if(cs.begin(), cs.end(), [](const Candidate& c) { return c.label == 1; }));
  for (std::size_t b = 0; b < kBins; ++b) {
    if (n[b] == 0) continue;
    const double mean = sum[b] / n[b], observed = static_cast<double>(persons[b]) / n[b];
    ece += static_cast<double>(n[b]) / static_cast<double>(cs.size()) * std::abs(mean - observed);
    fmt::print("    {:.1f}-{:.1f}  {:6d}  {:.3f}  {:.3f}\n", 0.1 * static_cast<double>(b),
               0.1 * static_cast<double>(b + 1), n[b], mean, observed);
    bins.push_back({{"from", 0.1 * static_cast<double>(b)},
                    {"candidates", n[b]},
                    {"mean_p", mean},
                    {"persons_share", observed}});
  }
  fmt::print("  expected calibration error {:.4f}\n  at P >= {:.2f}:\n", ece, threshold);
  nlohmann::json bands = nlohmann::json::array();
  for (const auto& [lo, hi] :
       std::vector<std::pair<double, double>>{{0, 10}, {10, 20}, {20, 30}, {30, 1e9}}) {
    int tp = 0, fn = 0, fp = 0;
    for (std::size_t i = 0; i < cs.size(); ++i) {
      if (cs[i].distance < lo || cs[i].distance >= hi) continue;
      const bool kept = p[i] >= threshold;
      if (cs[i].label == 1)
        (kept ? tp : fn)++;
      else if (kept)
        ++fp;
    }
    const std::string band =
        hi > 1e8 ? fmt::format("{:.0f}+ m", lo) : fmt::format("{:.0f}-{:.0f} m", lo, hi);
    fmt::print(
        "    {:9s} persons kept {:5.1f}% ({} of {}), precision {:5.1f}% ({} other objects "
        "kept)\n",
        band, 100.0 * tp / std::max(1, tp + fn), tp, tp + fn, 100.0 * tp / std::max(1, tp + fp),
        fp);
    bands.push_back({{"band", band}, {"persons", tp + fn}, {"kept", tp}, {"others_kept", fp}});
  }
  return {{"candidates", cs.size()},
          {"ece", ece},
          {"reliability", bins},
          {"bands", bands},
          {"threshold", threshold}};
}

std::vector<double> scores(const PersonVerifier& v, const std::vector<Candidate>& cs,
                           bool logistic_only) {
  std::vector<double> p;
  p.reserve(cs.size());
  for (const Candidate& c : cs) p.push_back(scoreOf(v, c, logistic_only));
  return p;
}

}  // namespace

void addVerifierCommands(CLI::App& app) {
  struct TrainArgs {
    SceneArgs scenes;
    std::filesystem::path out;
    double val_fraction = 0.2;
    bool point_net = true;
    int epochs = 30;
  };
  auto t = std::make_shared<TrainArgs>();
  t->scenes.sensors = "hdl64e,vlp16,vls128,random,random";  // waymo64 held out
  CLI::App* train = app.add_subcommand(
      "train-verifier",
      "Train the person verifier on generated street scenes (people against trees, posts, "
      "bicycles, fences, ...); writes the JSON that hmr run loads "
      "(resources/person_verifier.json)");
  addSceneOptions(train, t->scenes);
  train->add_option("--out", t->out, "Output JSON file")->required();
  train
      ->add_option("--val-fraction", t->val_fraction,
                   "Share of the scenes held out (the point network's temperature is fitted "
                   "on them)")
      ->capture_default_str();
#ifdef HMR_POINT_NET
  train->add_flag("!--no-point-net", t->point_net,
                  "The logistic classifier alone (version 1), without the point network");
  train->add_option("--epochs", t->epochs, "The point network's epochs")->capture_default_str();
#else
  t->point_net = false;
#endif
  train->callback([t] {
    const SceneArgs& a = t->scenes;
    checkSceneArgs(a);
    if (a.scenes < 2) throw InputError("--scenes: at least 2");
    if (t->val_fraction <= 0 || t->val_fraction >= 1) throw InputError("--val-fraction: in (0, 1)");
    const int val_scenes = std::max(1, static_cast<int>(a.scenes * t->val_fraction));
    // Train and val scenes from one seed sequence: scenes [0, scenes - val) and the rest.
    SceneArgs tr = a, va = a;
    tr.scenes = a.scenes - val_scenes;
    va.seed = mixSeed(a.seed, 0x76616c);
    va.scenes = val_scenes;
    const BodyModel model = loadBodyModel(resolveModelPath(a.model));
    const MotionLibrary lib = loadMotionsOrProcedural(a.motions, model, a.quiet);
    const std::vector<Candidate> train_c = drawCandidates(tr, model, lib),
                                 val_c = drawCandidates(va, model, lib);
    std::vector<VerifierFeatures> rows;
    std::vector<int> labels;
    for (const Candidate& c : train_c) {
      rows.push_back(c.features);
      labels.push_back(c.label);
    }
    PersonVerifier v = PersonVerifier::train(rows, labels);
    nlohmann::json trained_on = {{"command", "hmr train-verifier"},
                                 {"scenes", a.scenes},
                                 {"frames", a.frames},
                                 {"persons", a.persons},
                                 {"sensors", a.sensors},
                                 {"max_dropout", a.max_dropout},
                                 {"seed", a.seed},
                                 {"val_fraction", t->val_fraction}};
#ifdef HMR_POINT_NET
    if (t->point_net) {
      const auto samples = [&](const std::vector<Candidate>& cs) {
        std::vector<PersonNetSample> out;
        for (const Candidate& c : cs) {
          PersonNetSample s;
          s.points = c.points;
          const auto z = v.normalised(c.features);
          s.features.assign(z.begin(), z.end());
          s.label = c.label;
          out.push_back(std::move(s));
        }
        return out;
      };
      PersonNetOptions o;
      o.epochs = t->epochs;
      o.seed = a.seed;
      o.threads = a.threads;
      ProgressBar bar(!a.quiet);
      const PersonNetResult r = trainPersonNet(samples(train_c), samples(val_c), o,
                                               Control(nullptr, nullptr, bar.callback()));
      bar.finish();
      v.setPointNet(nlohmann::json::parse(r.point_net), "the trained point network");
      fmt::print(
          "point network: {} epochs in {:.0f} s, train loss {:.4f}; val loss {:.4f}, {:.4f} "
          "after temperature scaling (T = {:.3f})\n",
          o.epochs, r.seconds, r.train_loss, r.val_loss_before, r.val_loss_after, r.temperature);
      trained_on["point_net"] = {{"epochs", o.epochs},
                                 {"train_loss", r.train_loss},
                                 {"val_loss", r.val_loss_after},
                                 {"temperature", r.temperature}};
    }
#endif
    trained_on["train"] =
        report("train", train_c, scores(v, train_c, false), kDefaultMinPersonScore);
    trained_on["val"] = report("val", val_c, scores(v, val_c, false), kDefaultMinPersonScore);
    v.save(t->out, trained_on);
    fmt::print("wrote {}\n", t->out.string());
  });

  struct EvalArgs {
    SceneArgs scenes;
    std::filesystem::path verifier, json;
    double threshold = kDefaultMinPersonScore;
  };
  auto e = std::make_shared<EvalArgs>();
  e->scenes.seed = 9;
  e->scenes.scenes = 60;
  e->scenes.sensors = "waymo64";
  CLI::App* eval = app.add_subcommand(
      "eval-verifier",
      "The person verifier on generated street scenes it never saw: calibration (reliability "
      "diagram, expected calibration error) and persons kept / other objects kept by distance");
  addSceneOptions(eval, e->scenes);
  eval->add_option("--verifier", e->verifier,
                   "Verifier JSON (default: $HMR_VERIFIER, resources/person_verifier.json)");
  eval->add_option("--threshold", e->threshold, "P(person) a candidate needs")
      ->capture_default_str();
  eval->add_option("--json", e->json, "Also write the figures here");
  eval->callback([e] {
    checkSceneArgs(e->scenes);
    if (!(e->threshold >= 0 && e->threshold <= 1)) throw InputError("--threshold: in [0, 1]");
    const PersonVerifier v = PersonVerifier::load(app::resolveVerifierPath(e->verifier));
    const BodyModel model = loadBodyModel(resolveModelPath(e->scenes.model));
    const MotionLibrary lib = loadMotionsOrProcedural(e->scenes.motions, model, e->scenes.quiet);
    const std::vector<Candidate> cs = drawCandidates(e->scenes, model, lib);
    nlohmann::json j = {{"verifier", app::resolveVerifierPath(e->verifier).string()},
                        {"scenes", e->scenes.scenes},
                        {"seed", e->scenes.seed},
                        {"sensors", e->scenes.sensors}};
    j[v.learned() ? "point_net" : "logistic"] =
        report(v.learned() ? "point network" : "logistic classifier", cs, scores(v, cs, false),
               e->threshold);
    if (v.learned())
      j["logistic"] =
          report("its logistic classifier alone", cs, scores(v, cs, true), e->threshold);
    if (!e->json.empty()) writeJsonFile(e->json, j);
  });
}

}  // namespace hmr::cli
