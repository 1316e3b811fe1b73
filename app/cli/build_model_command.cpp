// hmr build-model: derive the OpenBody model from the MakeHuman assets.
#include <fmt/format.h>

#include <memory>

#include "commands.h"
#include "hmr/body/model_npz.h"
#include "hmr/body/openbody.h"

namespace hmr::cli {

void addBuildModelCommand(CLI::App& app) {
  auto options = std::make_shared<OpenBodyOptions>();
  auto out = std::make_shared<std::filesystem::path>();
  auto quiet = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand(
      "build-model", "Build the OpenBody model (SMPL-layout .npz) from the CC0 MakeHuman assets");
  cmd->add_option("--out", *out, "Output .npz")->required();
  cmd->add_option("--assets", options->assets_dir,
                  "MakeHuman asset folder (default: shared/makehuman)");
  cmd->add_option("--vertices", options->target_vertices, "Vertex count after reduction")
      ->capture_default_str();
  cmd->add_option("--samples", options->shape_samples, "Body shapes sampled for the shape space")
      ->capture_default_str();
  cmd->add_option("--seed", options->seed, "Seed of the shape sampler")->capture_default_str();
  cmd->add_flag("--quiet", *quiet, "No progress bar");
  cmd->callback([=] {
    if (options->assets_dir.empty()) options->assets_dir = defaultAssetsDir();
    requireValidOptions(options->Check(), {{"assets_dir", "--assets"},
                                           {"target_vertices", "--vertices"},
                                           {"shape_samples", "--samples"}});
    ProgressBar bar(!*quiet);
    OpenBodyReport r;
    const BodyModelData model = buildOpenBody(*options, &r, bar.callback());
    bar.finish();
    saveBodyModel(*out, model);
    fmt::print("OpenBody: {} -> {} vertices, {} faces; triangle quality min {:.2f} mean {:.2f}\n",
               r.input_vertices, r.vertices, r.faces, r.min_triangle_quality,
               r.mean_triangle_quality);
    fmt::print("  population height {:.3f} +- {:.3f} m;", r.sample_height_mean_m,
               r.sample_height_std_m);
    fmt::print(
        " mean height {:.3f} m; 10 betas explain {:.1f}% of shape variance; joint regressor "
        "rms {:.2f} mm, max {:.2f} mm\n",
        r.mean_height_m, 100 * r.shape_variance_kept, r.regressor_rms_mm, r.regressor_max_mm);
    std::string joints;
    for (int k = 0; k < kNumJoints; ++k)
      joints += fmt::format(" {}:{:.1f}", kSmplJointNames[static_cast<std::size_t>(k)],
                            r.regressor_joint_rms_mm[static_cast<std::size_t>(k)]);
    fmt::print("  joint regressor rms per joint (mm):{}\n", joints);
    std::string levels;
    for (const auto& lv : model.hierarchy.levels())
      levels += fmt::format(" {}/{}", lv.num_vertices, lv.faces.rows());
    fmt::print("  hierarchy (vertices/faces):{}\n  built in {:.1f} s -> {}\n", levels, r.seconds,
               out->string());
  });
}

}  // namespace hmr::cli
