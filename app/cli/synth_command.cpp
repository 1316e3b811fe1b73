// hmr synth persons | scene | export: synthetic LiDAR data from posed bodies; hmr train-verifier.
#include <fmt/format.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/frame/reader.h"
#include "hmr/io/mesh_io.h"
#include "hmr/scene/localize.h"
#include "hmr/scene/pipeline.h"
#include "hmr/scene/verify.h"
#include "hmr/sim/synth.h"

namespace hmr::cli {
namespace {

struct CommonArgs {
  std::string sensor = "hdl64e";
  std::filesystem::path motions, model, out;
  std::uint64_t seed = 1;
  int threads = 2;
  bool quiet = false;
  bool no_noise = false;
};

void addCommon(CLI::App* cmd, CommonArgs& a) {
  cmd->add_option("--sensor", a.sensor,
                  "Built-in sensor (hdl64e, vlp16, vls128, waymo64) or a JSON sensor file")
      ->capture_default_str();
  cmd->add_option("--motions", a.motions,
                  "Folder of BVH clips (default: the shared CMU and MakeHuman clips)");
  cmd->add_option("--model", a.model, "SMPL-layout .npz (default: the built OpenBody model)");
  cmd->add_option("--seed", a.seed, "Random seed; the same seed gives the same bytes")
      ->capture_default_str();
  cmd->add_option("--threads", a.threads, "Worker threads")->capture_default_str();
  cmd->add_option("--out", a.out, "Output folder")->required();
  cmd->add_flag("--quiet", a.quiet, "No progress bar");
  cmd->add_flag("--no-noise", a.no_noise, "No range noise or dropout");
}

MotionLibrary loadMotions(const CommonArgs& a, const BodyModel& model) {
  return loadMotionsOrProcedural(a.motions, model, a.quiet);
}

std::pair<double, double> parseRange(const std::string& text) {
  const auto colon = text.find(':');
  try {
    if (colon == std::string::npos) throw std::invalid_argument("no colon");
    return {std::stod(text.substr(0, colon)), std::stod(text.substr(colon + 1))};
  } catch (const std::exception&) {
    throw InputError(fmt::format("--distance '{}': expected MIN:MAX in metres, e.g. 5:25", text));
  }
}

}  // namespace

void addSynthCommand(CLI::App& app) {
  CLI::App* synth =
      app.add_subcommand("synth", "Synthetic LiDAR data: person crops or full scenes");
  synth->require_subcommand(1);

  auto pa = std::make_shared<CommonArgs>();
  auto po = std::make_shared<PersonDatasetOptions>();
  auto distance = std::make_shared<std::string>("5:25");
  auto poses = std::make_shared<std::string>("all");
  CLI::App* persons = synth->add_subcommand(
      "persons", "Person crops as the engine sees them, in shards with an index");
  addCommon(persons, *pa);
  persons->add_option("--count", po->count, "Number of person samples")->capture_default_str();
  persons->add_option("--distance", *distance, "Distance range MIN:MAX, metres")
      ->capture_default_str();
  persons
      ->add_option("--occluders", po->person.occluder_probability,
                   "Probability of an occluder in front")
      ->capture_default_str();
  persons->add_option("--min-points", po->person.min_points, "Redraw samples with fewer returns")
      ->capture_default_str();
  persons->add_option("--val-fraction", po->val_fraction, "Share of samples in the val split")
      ->capture_default_str();
  persons->add_option("--shard-size", po->shard_size, "Samples per shard")->capture_default_str();
  persons->add_flag("--vertices", po->vertices, "Store the ground-truth mesh vertices too");
  persons
      ->add_option("--poses", *poses,
                   "Poses to draw from: all, train, val, test or held-out (val + test: whole "
                   "subjects and kinds of activity `hmr train` leaves out; docs/engine.md)")
      ->capture_default_str();
  persons->callback([=] {
    PoseSamplerOptions pose_options;
    pose_options.clips = parseClipSplit(*poses, "--poses");
    std::tie(po->person.min_distance_m, po->person.max_distance_m) = parseRange(*distance);
    po->seed = pa->seed;
    po->person.noise = !pa->no_noise;
    requireValidOptions(po->Check(), {{"count", "--count"},
                                      {"person.min_distance_m", "--distance"},
                                      {"person.max_distance_m", "--distance"},
                                      {"person.occluder_probability", "--occluders"},
                                      {"person.min_points", "--min-points"},
                                      {"val_fraction", "--val-fraction"},
                                      {"shard_size", "--shard-size"}});
    const SensorModel sensor = loadSensor(pa->sensor);
    const BodyModel model = loadBodyModel(resolveModelPath(pa->model));
    const MotionLibrary lib = loadMotions(*pa, model);
    const PoseSampler sampler(&lib, model.numBetas(), pose_options);
    ProgressBar bar(!pa->quiet);
    Executor pool(pa->threads);
    const DatasetSummary s = writePersonDataset(pa->out, model, sampler, sensor, *po,
                                                Control{&pool, nullptr, bar.callback()});
    bar.finish();
    std::vector<int> pts = s.points_per_sample;
    std::sort(pts.begin(), pts.end());
    fmt::print(
        "wrote {} samples ({} train, {} val) to {} in {:.1f} s ({:.0f} samples/s); points per "
        "sample: median {}, "
        "10% {}, 90% {}\n",
        s.train + s.val, s.train, s.val, pa->out.string(), s.seconds,
        (s.train + s.val) / std::max(s.seconds, 1e-9), pts[pts.size() / 2], pts[pts.size() / 10],
        pts[pts.size() * 9 / 10]);
  });

  auto ex_dir = std::make_shared<std::filesystem::path>();
  auto ex_prefix = std::make_shared<std::filesystem::path>();
  auto ex_split = std::make_shared<std::string>("train");
  auto ex_index = std::make_shared<std::size_t>(0);
  auto ex_model = std::make_shared<std::filesystem::path>();
  CLI::App* exp = synth->add_subcommand(
      "export", "Write one person sample as PREFIX_points.ply and PREFIX_mesh.obj");
  exp->add_option("--dataset", *ex_dir, "Folder written by `hmr synth persons`")
      ->required()
      ->check(CLI::ExistingDirectory);
  exp->add_option("--split", *ex_split, "train or val")->capture_default_str();
  exp->add_option("--index", *ex_index, "Sample number within the split")->capture_default_str();
  exp->add_option("--model", *ex_model, "SMPL-layout .npz (default: the built OpenBody model)");
  exp->add_option("--out", *ex_prefix, "Output prefix")->required();
  exp->callback([=] {
    const PersonDataset data = PersonDataset::open(*ex_dir);
    const PersonSample s = data.get(*ex_split, *ex_index);
    const BodyModel model = loadBodyModel(resolveModelPath(*ex_model));
    // Sensor frame turned about z so that the person lies on +x: viewing along +x is the
    // sensor's view.
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(-std::atan2(s.centre.y(), s.centre.x()), Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    Points3 points(static_cast<Eigen::Index>(s.points.size()), 3);
    for (std::size_t i = 0; i < s.points.size(); ++i)
      points.row(static_cast<Eigen::Index>(i)) = (turn * s.points[i].cast<double>()).transpose();
    const std::string prefix = ex_prefix->string();
    writeMesh(prefix + "_points.ply", points, Faces3(0, 3));
    writeMesh(prefix + "_mesh.obj", model.forward(s.params).vertices * turn.transpose(),
              model.data().faces);
    fmt::print(
        "sample {} of '{}': {} points, distance {:.1f} m, occlusion {:.0f}%, activity {} -> "
        "{}_points.ply, {}_mesh.obj\n",
        *ex_index, *ex_split, s.points.size(), s.distance, 100 * s.occlusion,
        activityName(s.activity), prefix, prefix);
  });

  auto sa = std::make_shared<CommonArgs>();
  auto so = std::make_shared<SceneSynthOptions>();
  CLI::App* scene = synth->add_subcommand(
      "scene", "Full LiDAR frames with people walking along a street (trees, posts, cars, ...)");
  addCommon(scene, *sa);
  auto clutter = std::make_shared<std::string>("street");
  scene
      ->add_option("--clutter", *clutter,
                   "What stands beside the people: none, boxes (cars, poles, walls as boxes) or "
                   "street (trees, bushes, hedges, sign and lamp posts, bicycles, benches, "
                   "bollards, fences, facades, shaped cars)")
      ->check(CLI::IsMember({"none", "boxes", "street"}))
      ->capture_default_str();
  scene->add_option("--persons", so->persons, "Persons in the scene")->capture_default_str();
  scene->add_option("--frames", so->frames, "Frames (10 Hz)")->capture_default_str();
  scene->callback([=] {
    so->seed = sa->seed;
    so->clutter = *clutter == "none"    ? SceneClutter::kNone
                  : *clutter == "boxes" ? SceneClutter::kBoxes
                                        : SceneClutter::kStreet;
    so->noise = !sa->no_noise;
    requireValidOptions(so->Check(), {{"persons", "--persons"}, {"frames", "--frames"}});
    const SensorModel sensor = loadSensor(sa->sensor);
    const BodyModel model = loadBodyModel(resolveModelPath(sa->model));
    const MotionLibrary lib = loadMotions(*sa, model);
    ProgressBar bar(!sa->quiet);
    Executor pool(sa->threads);
    const SceneSummary s =
        writeScene(sa->out, model, &lib, sensor, *so, Control{&pool, nullptr, bar.callback()});
    bar.finish();
    int total = 0;
    for (const int n : s.person_points) total += n;
    fmt::print(
        "wrote {} frames with {} persons to {} in {:.1f} s; {:.0f} points per person on average\n",
        s.frames, so->persons, sa->out.string(), s.seconds,
        s.person_points.empty()
            ? 0.0
            : static_cast<double>(total) / static_cast<double>(s.person_points.size()));
  });
}

}  // namespace hmr::cli

// hmr train-verifier: the person verifier (hmr/scene/verify.h) from generated street scenes.
namespace hmr::cli {

void addTrainVerifierCommand(CLI::App& app) {
  struct Args {
    CommonArgs common;
    int scenes = 150, frames = 2, persons = 8;
    std::string sensors = "hdl64e,vls128,waymo64,vlp16";
    double max_dropout = 0.5;
    double val_fraction = 0.2;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "train-verifier",
      "Train the person verifier on generated street scenes (people against trees, posts, "
      "bicycles, fences, ...); writes the JSON that hmr run loads "
      "(resources/person_verifier.json)");
  addCommon(cmd, a->common);
  cmd->get_option("--out")->description("Output JSON file");
  cmd->add_option("--scenes", a->scenes, "Scenes to generate")->capture_default_str();
  cmd->add_option("--frames", a->frames, "Frames per scene")->capture_default_str();
  cmd->add_option("--persons", a->persons, "Persons per scene")->capture_default_str();
  cmd->add_option("--sensors", a->sensors, "Sensors, taken in turn (comma-separated)")
      ->capture_default_str();
  cmd->add_option("--max-dropout", a->max_dropout,
                  "Each frame loses a random share of its points, up to this (real scans return "
                  "fewer points than the simulator)")
      ->capture_default_str();
  cmd->add_option("--val-fraction", a->val_fraction, "Share of the scenes held out for validation")
      ->capture_default_str();
  cmd->callback([a] {
    if (a->scenes < 2) throw InputError("--scenes: at least 2");
    if (a->max_dropout < 0 || a->max_dropout >= 1) throw InputError("--max-dropout: in [0, 1)");
    if (a->val_fraction <= 0 || a->val_fraction >= 1) throw InputError("--val-fraction: in (0, 1)");
    std::vector<SensorModel> sensors;
    for (std::size_t from = 0; from <= a->sensors.size();) {
      const std::size_t comma = std::min(a->sensors.find(',', from), a->sensors.size());
      sensors.push_back(loadSensor(a->sensors.substr(from, comma - from)));
      from = comma + 1;
    }
    const BodyModel model = loadBodyModel(resolveModelPath(a->common.model));
    const MotionLibrary lib = loadMotions(a->common, model);
    const std::filesystem::path tmp =
        std::filesystem::temp_directory_path() / fmt::format("hmr-verifier-{}", ::getpid());
    Executor pool(a->common.threads);
    const int val_from = a->scenes - std::max(1, static_cast<int>(a->scenes * a->val_fraction));
    std::vector<VerifierFeatures> rows[2];
    std::vector<int> labels[2];
    ProgressBar bar(!a->common.quiet);
    for (int s = 0; s < a->scenes; ++s) {
      SceneSynthOptions so;
      so.persons = a->persons;
      so.frames = a->frames;
      so.seed = mixSeed(a->common.seed, static_cast<std::uint64_t>(s));
      so.clutter = SceneClutter::kStreet;
      std::filesystem::remove_all(tmp);
      writeScene(tmp, model, &lib, sensors[static_cast<std::size_t>(s) % sensors.size()], so,
                 Control{&pool});
      std::mt19937_64 rng(mixSeed(so.seed, 3));
      for (int f = 0; f < so.frames; ++f) {
        const Frame frame = ReaderRegistry::global().read(tmp / fmt::format("frame_{:06d}.pcd", f));
        // Dropout: keep each point with probability 1 - d.
        const double d = uniformIn(rng, 0, a->max_dropout);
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
          if (share > 0.2 && share < 0.6) continue;  // a person merged with clutter: neither
          const int split = s >= val_from ? 1 : 0;
          rows[split].push_back(verifierFeatures(cloud, c));
          labels[split].push_back(share >= 0.6 ? 1 : 0);
        }
      }
      bar.update(
          Progress{static_cast<std::size_t>(s + 1), static_cast<std::size_t>(a->scenes), "scenes"});
    }
    bar.finish();
    std::filesystem::remove_all(tmp);
    const PersonVerifier v = PersonVerifier::train(rows[0], labels[0]);
    auto report = [&](int split) {
      int tp = 0, fn = 0, fp = 0, tn = 0;
      for (std::size_t k = 0; k < rows[split].size(); ++k) {
        const bool said = v.score(rows[split][k]) >= kDefaultMinPersonScore;
        (labels[split][k] ? (said ? tp : fn) : (said ? fp : tn))++;
      }
      fmt::print(
          "{}: {} candidates ({} persons): at {:.2f} persons kept {:.1f}%, other objects "
          "kept {:.1f}%\n",
          split == 0 ? "train" : "val", rows[split].size(), tp + fn, kDefaultMinPersonScore,
          100.0 * tp / std::max(1, tp + fn), 100.0 * fp / std::max(1, fp + tn));
      return nlohmann::json{{"candidates", rows[split].size()},
                            {"persons", tp + fn},
                            {"persons_kept", tp},
                            {"others_kept", fp}};
    };
    const nlohmann::json train = report(0), val = report(1);
    v.save(a->common.out, {{"command", "hmr train-verifier"},
                           {"scenes", a->scenes},
                           {"frames", a->frames},
                           {"persons", a->persons},
                           {"sensors", a->sensors},
                           {"max_dropout", a->max_dropout},
                           {"seed", a->common.seed},
                           {"train", train},
                           {"val", val}});
    fmt::print("wrote {}\n", a->common.out.string());
  });
}

}  // namespace hmr::cli
