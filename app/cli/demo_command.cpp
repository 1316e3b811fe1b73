// hmr demo: the headless main job. The scene demo: generate a few HDL-64E frames with people
// along a street (trees, posts, bicycles, fences, facades, cars), find and verify the people,
// reconstruct their bodies and print a summary
// against the ground truth. Before it, the body model's examples (posed meshes, shape extremes,
// hierarchy levels) and one crop fitted from points + keypoints, and MeshIK.
#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/body/openbody.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/point_cloud.h"
#include "hmr/metrics/metrics.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/mesh_ik.h"

namespace hmr::cli {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Example {
  const char* name;
  BodyParams params;
};

std::vector<Example> examplePoses() {
  std::vector<Example> out;
  BodyParams walk;  // mid-stride: left leg forward, right back, arms swinging opposite
  walk.pose.row(1) << -25 * kDeg, 0, 0;
  walk.pose.row(4) << 15 * kDeg, 0, 0;
  walk.pose.row(2) << 20 * kDeg, 0, 0;
  walk.pose.row(5) << 35 * kDeg, 0, 0;
  walk.pose.row(16) << 0, 0, -70 * kDeg;
  walk.pose.row(17) << 0, 0, 70 * kDeg;
  walk.pose.row(16) += Eigen::RowVector3d(0, -20 * kDeg, 0);
  walk.pose.row(17) += Eigen::RowVector3d(0, -20 * kDeg, 0);
  out.push_back({"walk", walk});
  BodyParams sit;  // sitting: hips and knees at 90 degrees
  sit.pose.row(1) << -90 * kDeg, 0, 0;
  sit.pose.row(2) << -90 * kDeg, 0, 0;
  sit.pose.row(4) << 90 * kDeg, 0, 0;
  sit.pose.row(5) << 90 * kDeg, 0, 0;
  sit.pose.row(16) << 0, 0, -75 * kDeg;
  sit.pose.row(17) << 0, 0, 75 * kDeg;
  out.push_back({"sit", sit});
  BodyParams phone;  // right hand at the ear
  phone.pose.row(16) << 0, 0, -75 * kDeg;
  phone.pose.row(17) << 0, 40 * kDeg, 60 * kDeg;
  phone.pose.row(19) << 0, 140 * kDeg, 0;
  out.push_back({"phone", phone});
  return out;
}

void runDemo(const std::filesystem::path& out_dir, const std::filesystem::path& model_path,
             const std::string& engine, const std::filesystem::path& weights) {
  const std::filesystem::path path = resolveModelPath(model_path);
  const BodyModel model = loadBodyModel(path);
  fmt::print("body model {}: {} vertices, {} faces, {} shape components\n", path.string(),
             model.numVertices(), model.data().faces.rows(), model.numBetas());
  createDirectories(out_dir);
  const Faces3& faces = model.data().faces;
  const BodyOutput rest = model.forward(BodyParams{});
  writeMesh(out_dir / "rest.obj", rest.vertices, faces);
  fmt::print("  rest.obj            height {:.3f} m\n", standingHeight(rest.vertices));
  for (const Example& e : examplePoses()) {
    const BodyOutput posed = model.forward(e.params);
    const auto file = fmt::format("{}.obj", e.name);
    writeMesh(out_dir / file, posed.vertices, faces);
    writeJsonFile(out_dir / fmt::format("{}.json", e.name), bodyParamsToJson(e.params));
    fmt::print("  {:<19} MPERE vs rest {:.4f}, MPJPE vs rest {:.1f} cm\n", file,
               mpere(posed.vertices, rest.vertices, faces).value,
               100 * mpjpe(posed.joints, rest.joints));
  }
  for (int k = 0; k < std::min(2, model.numBetas()); ++k) {
    for (const double s : {-2.0, 2.0}) {
      BodyParams p;
      p.betas = Eigen::VectorXd::Zero(model.numBetas());
      p.betas[k] = s;
      const BodyOutput shaped = model.forward(p);
      const auto file =
          fmt::format("beta{}_{}{:.0f}.obj", k, s < 0 ? "minus" : "plus", std::abs(s));
      writeMesh(out_dir / file, shaped.vertices, faces);
      fmt::print("  {:<19} height {:.3f} m\n", file, standingHeight(shaped.vertices));
    }
  }
  const MeshHierarchy& h = model.data().hierarchy;
  std::string counts;
  for (int l = 0; l < h.numLevels(); ++l) {
    writeMesh(out_dir / fmt::format("level{}.obj", l), h.coarsen(rest.vertices, l),
              h.level(l).faces);
    counts += fmt::format(" {}", h.level(l).num_vertices);
  }
  fmt::print("  level0..{}.obj       hierarchy vertex counts:{}\n", h.numLevels() - 1, counts);

  // A simulated HDL-64E crop of a walking person (a motion-clip pose) at 10 m, fitted from its
  // points and noisy keypoints.
  const MotionLibrary motions = loadMotionsOrProcedural({}, model, true);
  const PoseSampler sampler(&motions, model.numBetas());
  PersonSynthOptions crop_options;
  crop_options.min_distance_m = 10;
  crop_options.max_distance_m = 10.01;
  crop_options.occluder_probability = 0;
  PersonSample crop;
  for (std::uint64_t seed = 7;; ++seed) {  // a walking pose where clips exist
    crop = synthesizePerson(model, sampler, builtinSensor("hdl64e"), crop_options, seed);
    if (crop.activity == Activity::kClip || motions.clips().empty()) break;
  }
  std::mt19937_64 rng(7);
  KeypointSet keypoints;
  for (int k = 0; k < kNumJoints; ++k) {
    for (int c = 0; c < 3; ++c) keypoints.positions(k, c) = crop.joints(k, c) + gaussian(rng, 0.02);
    keypoints.weight[static_cast<std::size_t>(k)] = 1;
  }
  const PosePrior prior = PosePrior::load(resolvePosePriorPath({}));
  const FitResult fit = fitBody(model, &prior, keypoints, crop.points, FitOptions{});
  Points3 points(static_cast<Eigen::Index>(crop.points.size()), 3);
  for (std::size_t i = 0; i < crop.points.size(); ++i)
    points.row(static_cast<Eigen::Index>(i)) = crop.points[i].cast<double>().transpose();
  writeMesh(out_dir / "crop_points.ply", points, Faces3(0, 3));
  writeMesh(out_dir / "crop_truth.obj", crop.vertices, faces);
  writeMesh(out_dir / "crop_fit.obj", fit.body.vertices, faces);
  fmt::print(
      "  crop_*.ply/obj       HDL-64E crop at 10 m: {} points ({}); fit from points + keypoints (2 "
      "cm noise): "
      "MPVPE {:.1f} cm, MPERE {:.3f}, {} in {:.0f} ms\n",
      crop.points.size(), crop.source, 100 * mpvpe(fit.body.vertices, crop.vertices),
      mpere(fit.body.vertices, crop.vertices, faces).value,
      terminationName(fit.summary.termination), 1000 * fit.summary.seconds);
  // MeshIK on the true mesh with 1 cm noise: the parameters and a smooth mesh come back.
  Points3 noisy = crop.vertices;
  for (Eigen::Index i = 0; i < noisy.size(); ++i) noisy.data()[i] += gaussian(rng, 0.01);
  const MeshIkResult ik = MeshIk(model).solve(noisy);
  fmt::print(
      "  MeshIK               on that mesh with 1 cm noise: MPVPE {:.2f} cm, MPERE {:.3f} (noisy "
      "input {:.3f})\n",
      100 * mpvpe(ik.vertices, crop.vertices), mpere(ik.vertices, crop.vertices, faces).value,
      mpere(noisy, crop.vertices, faces).value);
  fmt::print("wrote meshes to {}\n", out_dir.string());

  // The scene demo.
  SceneSynthOptions scene;
  scene.persons = 8;
  scene.frames = 3;
  scene.seed = 2;
  const auto scene_dir = out_dir / "scene";
  writeScene(scene_dir, model, &motions, builtinSensor("hdl64e"), scene);
  fmt::print(
      "\nscene: {} HDL-64E frames with {} people along a street (trees, bushes, posts, "
      "bicycles, benches, fences, facades, cars) in {}\n",
      scene.frames, scene.persons, scene_dir.string());
  BatchOptions run;
  run.resume = false;
  run.pipeline.engine = resolveEngine(engine, weights);
  const auto results = out_dir / "results";
  // Frame 0's people, to look at: each person's points (box + 0.2 m) with the reconstructed
  // and the true body, turned about z so that the sensor looks along +x at them.
  std::optional<FrameResult> first;
  std::vector<PersonAnnotation> truth;
  PointCloud cloud;
  runScene(
      scene_dir, results, model_path, {}, run, true, 2,
      [&](const FrameOutcome& o) {
        if (o.ref.id != "frame_000000" || o.frame == nullptr) return;
        first = o.result;
        truth = o.truth;
        cloud = o.frame->cloud;
      },
      weights);
  if (!first) throw Error("demo: frame 0 of the generated scene was not processed");
  int written = 0;
  for (const PersonResult& p : first->persons) {
    if (!p.reconstructed || p.annotation_id < 1 || written >= 4) continue;
    const Eigen::Matrix3d turn =
        Eigen::AngleAxisd(-std::atan2(p.box.center.y(), p.box.center.x()), Eigen::Vector3d::UnitZ())
            .toRotationMatrix();
    std::vector<Eigen::RowVector3d> rows;
    for (const auto& q : cloud.points) {
      if (p.box.contains(q.cast<double>(), 0.2))
        rows.push_back((turn * q.cast<double>()).transpose());
    }
    Points3 pts(static_cast<Eigen::Index>(rows.size()), 3);
    for (std::size_t i = 0; i < rows.size(); ++i) pts.row(static_cast<Eigen::Index>(i)) = rows[i];
    const std::string stem = fmt::format("scene_person{}", written);
    writeMesh(out_dir / (stem + "_points.ply"), pts, Faces3(0, 3));
    writeMesh(out_dir / (stem + "_fit.obj"), model.forward(p.params).vertices * turn.transpose(),
              faces);
    for (const PersonAnnotation& t : truth) {
      if (t.id != p.annotation_id || !t.params) continue;
      writeMesh(out_dir / (stem + "_truth.obj"),
                model.forward(*t.params).vertices * turn.transpose(), faces);
    }
    ++written;
  }
  fmt::print(
      "wrote per-frame results to {}; frame 0's people as scene_person*_points.ply with "
      "_fit.obj and _truth.obj\n",
      results.string());
}

}  // namespace

void addDemoCommand(CLI::App& app) {
  auto out = std::make_shared<std::filesystem::path>("demo_out");
  auto model = std::make_shared<std::filesystem::path>();
  CLI::App* cmd = app.add_subcommand("demo", "Headless demo on the built-in default body model");
  cmd->add_option("--out", *out, "Output folder")->capture_default_str();
  auto engine = std::make_shared<std::string>("auto");
  auto weights = std::make_shared<std::filesystem::path>();
  cmd->add_option("--model", *model, "SMPL-layout .npz (default: the built OpenBody model)");
  addEngineOptions(cmd, *engine, *weights);
  cmd->callback([=] { runDemo(*out, *model, *engine, *weights); });
}

}  // namespace hmr::cli
