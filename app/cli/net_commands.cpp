// hmr infer and hmr eval: the learned engine on one crop, and the paper's table on a dataset.
#include <fmt/format.h>

#include <array>
#include <chrono>
#include <nlohmann/json.hpp>

#include "commands.h"
#include "hmr/body/keypoints.h"
#include "hmr/body/model_npz.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/metrics/metrics.h"
#include "hmr/net/lidar_hmr.h"
#include "hmr/sim/synth.h"
#include "hmr/solve/fit.h"
#include "network_body.h"
#ifdef HMR_HAVE_RENDER
#include "hmr/widgets/chart.h"
#endif

namespace hmr::cli {
namespace {

Points3 evalJoints(const JointPositions& joints) {
  Points3 out(kNetJoints, 3);
  for (int k = 0; k < kNetJoints; ++k)
    out.row(k) = joints.row(kEvalJoints[static_cast<std::size_t>(k)]);
  return out;
}

template <class M>
Points3 asPoints(const M& m) {
  Points3 out(m.rows(), 3);
  for (Eigen::Index i = 0; i < m.rows(); ++i) out.row(i) = m.row(i);
  return out;
}

// The rows of the paper's table (Table 1 / the ablations), in order, then --decompose's: bodies
// that take the pose or the betas from the ground truth, which split LiDAR-HMR's mesh error into
// its pose and shape parts.
constexpr std::array<const char*, 8> kRows = {"PRN",
                                              "PRN+MRN",
                                              "LiDAR-HMR",
                                              "LiDAR-HMR+fit",
                                              "Smplify-Cloud",
                                              "true pose, mean shape",
                                              "true pose, LiDAR-HMR shape",
                                              "LiDAR-HMR pose, true shape"};
constexpr std::size_t kFirstDecomposeRow = 5;

// `params` with `betas`, moved so that its root joint stays where `params` puts it.
BodyParams withBetas(const BodyModel& model, BodyParams params, const Eigen::VectorXd& betas) {
  params.transl += model.restJoints(params.betas).row(0).transpose() -
                   model.restJoints(betas).row(0).transpose();
  params.betas = betas;
  return params;
}
// Points per person bins of the paper's figure.
constexpr std::array<const char*, 5> kBins = {"all", "<50", "50-100", "100-300", ">300"};
int binOf(std::size_t points) {
  return points < 50 ? 1 : points < 100 ? 2 : points <= 300 ? 3 : 4;
}

struct Sums {
  double mpjpe = 0, pa = 0, mpvpe = 0, mpere = 0;
  int n = 0, n_mesh = 0;
  void add(double j, double p, double v, double e, bool mesh) {
    mpjpe += j;
    pa += p;
    ++n;
    if (mesh) {
      mpvpe += v;
      mpere += e;
      ++n_mesh;
    }
  }
  nlohmann::json json() const {
    nlohmann::json j = {{"persons", n}};
    const auto mean = [](double s, int k) {
      return k ? nlohmann::json(s / k) : nlohmann::json(nullptr);
    };
    j["mpjpe_cm"] = mean(100 * mpjpe, n);
    j["pa_mpjpe_cm"] = mean(100 * pa, n);
    j["mpvpe_cm"] = mean(100 * mpvpe, n_mesh);
    j["mpere"] = mean(mpere, n_mesh);
    return j;
  }
};

}  // namespace

void addNetCommands(CLI::App& app) {
  // ---- hmr infer ----
  struct InferArgs {
    std::filesystem::path points, out, mesh, weights, model;
  };
  auto ia = std::make_shared<InferArgs>();
  CLI::App* infer =
      app.add_subcommand("infer", "The learned engine (LiDAR-HMR) on one person crop");
  infer->add_option("--points", ia->points, "The person's points (.pcd, .ply, any reader)")
      ->required();
  infer->add_option("--out", ia->out, "Result JSON (smplx keys, joints, timings)")->required();
  infer->add_option("--mesh", ia->mesh, "Also write the body mesh (.obj or .ply)");
  infer->add_option("--weights", ia->weights,
                    "Weights (default resources/lidar_hmr.pt; $HMR_WEIGHTS)");
  infer->add_option("--model", ia->model, "SMPL-layout .npz (default: the built OpenBody model)");
  infer->callback([ia] {
    auto model = std::make_shared<const BodyModel>(loadBodyModel(resolveModelPath(ia->model)));
    const LidarHmrNet net = LidarHmrNet::load(resolveWeightsPath(ia->weights), model);
    PointCloud crop;
    crop.points = readCropPoints(ia->points);
    if (crop.points.empty()) throw InputError(ia->points.string() + ": the point crop is empty");
    const NetResult r = net.infer(crop);
    nlohmann::json out = bodyParamsToJson(r.params);
    out["joints"] = jointsToJson(r.joints);
    nlohmann::json prn = nlohmann::json::array();
    for (int k = 0; k < kNetJoints; ++k)
      prn.push_back({r.prn_joints(k, 0), r.prn_joints(k, 1), r.prn_joints(k, 2)});
    out["prn_joints"] = prn;
    out["timings_ms"] = {{"prepare", r.timings.prepare_ms},
                         {"prn", r.timings.prn_ms},
                         {"mrn", r.timings.mrn_ms},
                         {"mesh_ik", r.timings.mesh_ik_ms},
                         {"total", r.timings.total_ms}};
    double person = 0;
    for (float c : r.person_confidence) person += c;
    out["person_confidence_mean"] =
        r.person_confidence.empty() ? 0.0 : person / r.person_confidence.size();
    out["body_model"] = model->data().name;
    writeJsonFile(ia->out, out);
    if (!ia->mesh.empty()) writeMesh(ia->mesh, r.vertices, model->data().faces);
    fmt::print("infer: {} points, {:.1f} ms (PRN {:.1f}, MRN {:.1f}, MeshIK {:.1f}) -> {}\n",
               crop.points.size(), r.timings.total_ms, r.timings.prn_ms, r.timings.mrn_ms,
               r.timings.mesh_ik_ms, ia->out.string());
  });

  // ---- hmr eval ----
  struct EvalArgs {
    std::filesystem::path data, weights, model, prior, json, plot;
    std::string split = "val";
    int count = 200;
    bool no_fit = false, no_smplify = false, decompose = false, quiet = false;
  };
  auto ea = std::make_shared<EvalArgs>();
  CLI::App* eval = app.add_subcommand(
      "eval",
      "The paper's table (PRN, PRN+MRN, LiDAR-HMR, +fit, Smplify-Cloud) on a person dataset");
  eval->add_option("--data", ea->data, "A person dataset (hmr synth persons --out)")
      ->required()
      ->check(CLI::ExistingDirectory);
  eval->add_option("--split", ea->split, "train or val (default val)");
  eval->add_option("--count", ea->count, "At most this many persons (default 200)")
      ->check(CLI::PositiveNumber);
  eval->add_option("--weights", ea->weights,
                   "Weights (default resources/lidar_hmr.pt; $HMR_WEIGHTS)");
  eval->add_option("--model", ea->model, "SMPL-layout .npz (default: the built OpenBody model)");
  eval->add_option("--prior", ea->prior, "Pose prior .npz for the fits");
  eval->add_option("--json", ea->json, "Write the table as JSON");
  eval->add_option("--plot", ea->plot, "Write MPVPE against points per person as PNG (VTK chart)");
  eval->add_flag("--no-fit", ea->no_fit, "Leave out the LiDAR-HMR+fit row");
  eval->add_flag("--no-smplify", ea->no_smplify, "Leave out the Smplify-Cloud row (the slowest)");
  eval->add_flag(
      "--decompose", ea->decompose,
      "Add rows with the true pose or the true betas (the pose and shape parts of the error)");
  eval->add_flag("--quiet", ea->quiet, "No progress bar");
  eval->callback([ea] {
    if (ea->split != "train" && ea->split != "val")
      throw InputError(fmt::format("--split '{}': expected train or val", ea->split));
    auto model = std::make_shared<const BodyModel>(loadBodyModel(resolveModelPath(ea->model)));
    const LidarHmrNet net = LidarHmrNet::load(resolveWeightsPath(ea->weights), model);
    const PosePrior prior = PosePrior::load(resolvePosePriorPath(ea->prior));
    const PersonDataset data = PersonDataset::open(ea->data);
    const std::size_t n =
        std::min<std::size_t>(data.size(ea->split), static_cast<std::size_t>(ea->count));
    if (n == 0)
      throw InputError(fmt::format("{}: the {} split is empty", ea->data.string(), ea->split));
    std::array<std::array<Sums, kBins.size()>, kRows.size()> table{};
    std::vector<double> plot_points, plot_net, plot_smplify;
    double net_ms = 0;
    const PipelineOptions pipeline;
    ProgressBar bar(!ea->quiet);
    const Faces3& faces = model->data().faces;
    for (std::size_t i = 0; i < n; ++i) {
      const PersonSample s = data.get(ea->split, i);
      bar.update({i, n, "eval"});
      if (s.points.empty()) continue;
      const BodyOutput truth = model->forward(s.params);
      const Points3 gt15 = evalJoints(truth.joints);
      const int bin = binOf(s.points.size());
      auto add = [&](std::size_t row, const Points3& j15, const Points3* mesh) {
        const double v = mesh ? mpvpe(*mesh, truth.vertices) : 0;
        const double e = mesh ? mpere(*mesh, truth.vertices, faces).value : 0;
        for (int b : {0, bin})
          table[row][static_cast<std::size_t>(b)].add(mpjpe(j15, gt15), paMpjpe(j15, gt15), v, e,
                                                      mesh != nullptr);
        return v;
      };
      PointCloud crop;
      crop.points = s.points;
      const NetResult r = net.infer(crop);
      net_ms += r.timings.total_ms;
      add(0, asPoints(r.prn_joints), nullptr);
      add(1, evalJoints(model->regressJoints(r.levels[0])), &r.levels[0]);
      const double v_net = add(2, evalJoints(r.joints), &r.vertices);
      plot_points.push_back(static_cast<double>(s.points.size()));
      plot_net.push_back(100 * v_net);
      if (!ea->no_fit) {
        // As hmr run's lidar-hmr+fit does it (its default options).
        const FitResult f =
            fitFromNetwork(*model, &prior, app::networkBody(r), {}, s.points, pipeline);
        add(3, evalJoints(f.body.joints), &f.body.vertices);
      }
      if (!ea->no_smplify) {
        const FitResult f = fitFromColdStart(*model, &prior, KeypointSet{}, s.points, {}, 4);
        plot_smplify.push_back(100 * add(4, evalJoints(f.body.joints), &f.body.vertices));
      }
      if (ea->decompose) {
        const auto row = [&](std::size_t k, const BodyParams& p) {
          const BodyOutput body = model->forward(p);
          add(k, evalJoints(body.joints), &body.vertices);
        };
        row(kFirstDecomposeRow,
            withBetas(*model, s.params, Eigen::VectorXd::Zero(s.params.betas.size())));
        row(kFirstDecomposeRow + 1, withBetas(*model, s.params, r.params.betas));
        row(kFirstDecomposeRow + 2, withBetas(*model, r.params, s.params.betas));
      }
    }
    bar.finish();
    nlohmann::json out = {{"data", ea->data.string()},
                          {"split", ea->split},
                          {"persons", n},
                          {"net_ms_per_person", net_ms / static_cast<double>(n)}};
    fmt::print("{} persons of {} ({}); LiDAR-HMR {:.1f} ms per person\n", n, ea->data.string(),
               ea->split, net_ms / static_cast<double>(n));
    fmt::print("{:<26} {:>6} {:>9} {:>12} {:>9} {:>7}\n", "row", "bin", "MPJPE cm", "PA-MPJPE cm",
               "MPVPE cm", "MPERE");
    for (std::size_t row = 0; row < kRows.size(); ++row) {
      if ((row == 3 && ea->no_fit) || (row == 4 && ea->no_smplify) ||
          (row >= kFirstDecomposeRow && !ea->decompose))
        continue;
      nlohmann::json bins;
      for (std::size_t b = 0; b < kBins.size(); ++b) {
        const Sums& x = table[row][b];
        bins[kBins[b]] = x.json();
        if (x.n == 0) continue;
        fmt::print("{:<26} {:>6} {:>9.2f} {:>12.2f} {:>9} {:>7}\n", kRows[row], kBins[b],
                   100 * x.mpjpe / x.n, 100 * x.pa / x.n,
                   x.n_mesh ? fmt::format("{:.2f}", 100 * x.mpvpe / x.n_mesh) : "-",
                   x.n_mesh ? fmt::format("{:.3f}", x.mpere / x.n_mesh) : "-");
      }
      out["rows"][kRows[row]] = bins;
    }
    if (!ea->json.empty()) writeJsonFile(ea->json, out);
    if (!ea->plot.empty()) {
#ifdef HMR_HAVE_RENDER
      widgets::ScatterChart chart;
      chart.title = "MPVPE against points per person";
      chart.x_label = "points on the person (log)";
      chart.y_label = "MPVPE (cm)";
      chart.log_x = true;
      chart.series.push_back({"LiDAR-HMR", plot_points, plot_net, {40, 90, 200}});
      if (!plot_smplify.empty())
        chart.series.push_back({"Smplify-Cloud", plot_points, plot_smplify, {220, 120, 30}});
      widgets::writePng(ea->plot, widgets::renderScatterChart(chart, 1000, 600).image);
#else
      throw InputError("--plot: this build has no scene layer (VTK)");
#endif
    }
  });
}

}  // namespace hmr::cli
