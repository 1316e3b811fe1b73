// hmr synth persons | scene | export: synthetic LiDAR data from posed bodies.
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
                   "Poses to draw from: all, train, val, test, held-out (val + test: whole "
                   "subjects and kinds of activity `hmr train` leaves out), fifth-train or "
                   "fifth-held-out (the earlier split by clip index; docs/engine.md)")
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
  scene
      ->add_option("--crossings", so->crossings,
                   "Pairs of walkers whose paths cross mid-sequence (2 of the persons each)")
      ->capture_default_str();
  scene
      ->add_option("--groups", so->groups,
                   "Pairs walking side by side 0.7-0.9 m apart (2 of the persons each)")
      ->capture_default_str();
  scene->add_flag("--idle-motion", so->idle_motion,
                  "Standing people sway, turn slowly and gesture (instead of a frozen pose)");
  scene->callback([=] {
    so->seed = sa->seed;
    so->clutter = *clutter == "none"    ? SceneClutter::kNone
                  : *clutter == "boxes" ? SceneClutter::kBoxes
                                        : SceneClutter::kStreet;
    so->noise = !sa->no_noise;
    requireValidOptions(so->Check(), {{"persons", "--persons"},
                                      {"frames", "--frames"},
                                      {"crossings", "--crossings"},
                                      {"groups", "--groups"}});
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
