// hmr fit: fit the body model to a person's points and keypoints (Smplify-Cloud);
// hmr train-pose-prior: the Gaussian-mixture pose prior the fit uses.
#include <fmt/format.h>

#include <memory>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/core/error.h"
#include "hmr/frame/reader.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/sim/pose_sampler.h"
#include "hmr/solve/fit.h"
#include "hmr/solve/refit.h"

namespace hmr::cli {
namespace {}  // namespace

void addFitCommand(CLI::App& app) {
  struct Args {
    std::filesystem::path points, keypoints, out, mesh, model, prior, init;
    FitOptions options;
    bool no_prior = false;
    int heading_starts = 4;
  };
  auto a = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "fit", "Fit the body model to a person's points and 3D keypoints (Smplify-Cloud)");
  cmd->add_option("--points", a->points, "Person crop (a point cloud: PCD, PLY, LAS, ...)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--keypoints", a->keypoints,
                  "Keypoints JSON: {\"joints\": [24 x [x,y,z] or null], \"weights\": [...]}")
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "Result JSON")->required();
  cmd->add_option("--mesh", a->mesh, "Also write the fitted mesh (.obj or .ply)");
  cmd->add_option(
         "--init", a->init,
         "The body to correct (JSON with smplx keys, e.g. the studio's X_engine.json): the "
         "studio's correction refit from it, --keypoints the corrected joints (its "
         "defaults; --keypoint-sigma and --point-sigma do not apply)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--model", a->model, "SMPL-layout .npz (default: the built OpenBody model)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--prior", a->prior, "Pose prior .npz (default: resources/pose_prior.npz)")
      ->check(CLI::ExistingFile);
  cmd->add_flag("--no-prior", a->no_prior, "Fit without the pose prior");
  cmd->add_option("--heading-starts", a->heading_starts,
                  "Starting headings of a cold start from points (fewer than 5 keypoints), as in "
                  "hmr run")
      ->check(CLI::Range(1, 16))
      ->capture_default_str();
  cmd->add_option("--keypoint-sigma", a->options.keypoint_sigma_m, "Keypoint noise, metres")
      ->capture_default_str();
  cmd->add_option("--point-sigma", a->options.point_sigma_m, "Point noise, metres")
      ->capture_default_str();
  cmd->callback([a] {
    if (a->points.empty() && a->keypoints.empty())
      throw InputError("fit: give --points, --keypoints or both");
    requireValidOptions(a->options.Check(), {{"keypoint_sigma_m", "--keypoint-sigma"},
                                             {"point_sigma_m", "--point-sigma"}});
    const BodyModel model = loadBodyModel(resolveModelPath(a->model));
    std::unique_ptr<PosePrior> prior;
    if (!a->no_prior)
      prior = std::make_unique<PosePrior>(PosePrior::load(resolvePosePriorPath(a->prior)));
    KeypointSet kp;
    if (!a->keypoints.empty())
      kp = KeypointSet::fromJson(readJsonFile(a->keypoints), a->keypoints.string());
    std::vector<Eigen::Vector3f> points;
    if (!a->points.empty()) {
      points = readCropPoints(a->points);
      if (points.empty()) throw InputError(a->points.string() + ": the point crop is empty");
    }
    FitResult r;
    if (!a->init.empty()) {  // what the studio's refit does (Document::refit, the same defaults)
      Corrections corrections;
      for (int k = 0; k < kNumJoints; ++k) {
        corrections.set[static_cast<std::size_t>(k)] = kp.weight[static_cast<std::size_t>(k)] > 0;
        corrections.positions.row(k) = kp.positions.row(k);
      }
      RefitResult f = refitBody(model, prior.get(), readBodyParams(a->init), corrections, points,
                                RefitOptions{}, RefitMode::kFinal);
      r = {std::move(f.params), std::move(f.body), f.summary};
    } else {
      r = fitFromColdStart(model, prior.get(), kp, points, a->options, a->heading_starts);
    }
    nlohmann::json out = bodyParamsToJson(r.params);
    out["joints"] = jointsToJson(r.body.joints);
    out["summary"] = fitSummaryToJson(r.summary);
    out["body_model"] = model.data().name;
    writeJsonFile(a->out, out);
    if (!a->mesh.empty()) writeMesh(a->mesh, r.body.vertices, model.data().faces);
    fmt::print("fit: {} ({} iterations, cost {:.4g} -> {:.4g}, {:.0f} ms) -> {}\n",
               terminationName(r.summary.termination), r.summary.iterations, r.summary.initial_cost,
               r.summary.final_cost, 1000 * r.summary.seconds, a->out.string());
  });

  auto motions = std::make_shared<std::filesystem::path>();
  auto out = std::make_shared<std::filesystem::path>();
  auto model_path = std::make_shared<std::filesystem::path>();
  auto components = std::make_shared<int>(8);
  auto seed = std::make_shared<std::uint64_t>(1);
  CLI::App* train = app.add_subcommand(
      "train-pose-prior",
      "Train the Gaussian-mixture pose prior from motion clips and procedural poses");
  train->add_option("--motions", *motions, "Folder of BVH clips (default: the shared clips)");
  train->add_option("--out", *out, "Output .npz")->required();
  train->add_option("--components", *components, "Mixture components")->capture_default_str();
  train->add_option("--seed", *seed, "Seed")->capture_default_str();
  train->add_option("--model", *model_path,
                    "Body model the clips are retargeted to (default: OpenBody)");
  train->callback([=] {
    const BodyModel model = loadBodyModel(resolveModelPath(*model_path));
    const std::filesystem::path dir = motions->empty() ? defaultAssetsDir() / "motions" : *motions;
    const MotionLibrary lib = MotionLibrary::load(dir, model);
    std::vector<Eigen::VectorXd> poses;
    auto add = [&](const BodyParams& p) {
      Eigen::VectorXd v(kBodyPoseDims);
      for (int k = 1; k < kNumJoints; ++k) v.segment<3>(3 * (k - 1)) = p.pose.row(k).transpose();
      poses.push_back(v);
    };
    for (const PoseClip& c : lib.clips()) {
      for (std::size_t f = 0; f < c.frames.size(); f += 4) {  // 30 Hz is plenty
        add(c.frames[f]);
        add(mirrorParams(c.frames[f]));
      }
    }
    const std::size_t clip_poses = poses.size();
    const PoseSampler sampler(nullptr, model.numBetas());
    std::mt19937_64 rng(*seed);
    for (std::size_t i = 0; i < clip_poses / 3; ++i) add(sampler.sample(rng).params);
    ProgressBar bar;
    const PosePrior prior = PosePrior::train(poses, *components, *seed, 40, 1e-3, bar.callback());
    bar.finish();
    prior.save(*out);
    fmt::print(
        "pose prior: {} components from {} poses ({} from {} clips, {} procedural); mean "
        "log-likelihood {:.2f} -> {}\n",
        *components, poses.size(), clip_poses, lib.clips().size(), poses.size() - clip_poses,
        prior.meanLogLikelihood(poses), out->string());
  });
}

}  // namespace hmr::cli
