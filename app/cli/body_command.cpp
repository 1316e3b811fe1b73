// hmr body: write a posed body mesh (or a coarse level of its vertex hierarchy).
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/body/openbody.h"
#include "hmr/core/error.h"
#include "hmr/io/mesh_io.h"

namespace hmr::cli {
namespace {

struct BodyArgs {
  std::filesystem::path out, pose, model;
  std::vector<double> betas;
  int level = 0;
};

void runBody(const BodyArgs& args) {
  const BodyModel model = loadBodyModel(resolveModelPath(args.model));
  BodyParams params;
  if (!args.pose.empty()) params = readBodyParams(args.pose);
  if (!args.betas.empty()) {
    if (static_cast<int>(args.betas.size()) > model.numBetas()) {
      throw InputError(fmt::format("--betas: {} values given, the model has {} shape components",
                                   args.betas.size(), model.numBetas()));
    }
    params.betas = Eigen::Map<const Eigen::VectorXd>(args.betas.data(),
                                                     static_cast<Eigen::Index>(args.betas.size()));
  }
  const BodyOutput out = model.forward(params);
  const MeshHierarchy& h = model.data().hierarchy;
  if (args.level < 0 || args.level >= h.numLevels()) {
    throw InputError(fmt::format("--level {}: the model's hierarchy has levels 0..{}", args.level,
                                 h.numLevels() - 1));
  }
  const Points3 vertices = h.coarsen(out.vertices, args.level);
  writeMesh(args.out, vertices, h.level(args.level).faces);
  fmt::print("wrote {} ({} vertices, {} faces, level {}, height {:.3f} m)\n", args.out.string(),
             vertices.rows(), h.level(args.level).faces.rows(), args.level,
             standingHeight(out.vertices));
}

}  // namespace

void addBodyCommand(CLI::App& app) {
  auto args = std::make_shared<BodyArgs>();
  CLI::App* cmd = app.add_subcommand("body", "Write a posed body-model mesh (OBJ or PLY)");
  cmd->add_option("--out", args->out, "Output mesh (.obj or .ply)")->required();
  cmd->add_option("--betas", args->betas,
                  "Shape coefficients b0,b1,... (overrides the pose file's)")
      ->delimiter(',');
  cmd->add_option("--pose", args->pose,
                  "JSON with global_orient (3), body_pose (69), betas, transl")
      ->check(CLI::ExistingFile);
  cmd->add_option("--model", args->model, "SMPL-layout .npz (default: the built OpenBody model)")
      ->check(CLI::ExistingFile);
  cmd->add_option("--level", args->level, "Hierarchy level to write: 0 = full mesh, 9 = coarsest")
      ->check(CLI::Range(0, 32));
  cmd->callback([args] { runBody(*args); });
}

}  // namespace hmr::cli
