#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numbers>
#include <random>

#include "hmr/body/decimate.h"
#include "hmr/body/openbody.h"
#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "makehuman_assets.h"
#include "nnls.h"

namespace hmr {

using detail::MakeHumanAssets;
using detail::ShapeTarget;
using SparseRow = Eigen::SparseMatrix<double, Eigen::RowMajor>;

std::string OpenBodyOptions::Check() const {
  return OptionCheck()
      .require(!assets_dir.empty(), "assets_dir", "name the MakeHuman asset folder",
               assets_dir.string())
      .require(target_vertices >= 100, "target_vertices", "be >= 100", target_vertices)
      .require(shape_samples >= 20, "shape_samples", "be >= 20", shape_samples)
      .problem();
}

namespace {

const JsonFields<OpenBodyOptions>& openBodyOptionsFields() {
  static const JsonFields<OpenBodyOptions> fields =
      JsonFields<OpenBodyOptions>()
          .add("assets_dir", &OpenBodyOptions::assets_dir)
          .add("target_vertices", &OpenBodyOptions::target_vertices)
          .add("shape_samples", &OpenBodyOptions::shape_samples)
          .add("seed", &OpenBodyOptions::seed);
  return fields;
}

}  // namespace

nlohmann::json toJson(const OpenBodyOptions& options) {
  nlohmann::json j;
  openBodyOptionsFields().write(options, j);
  return j;
}

OpenBodyOptions openBodyOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(openBodyOptionsFields(), json, what);
}

double standingHeight(const Points3& vertices) {
  return vertices.rows() == 0 ? 0.0 : vertices.col(1).maxCoeff() - vertices.col(1).minCoeff();
}

namespace {

constexpr double kMetresPerUnit = 0.1;  // MakeHuman stores decimetres
// Where the mean body's pelvis joint sits in the model frame: where SMPL's sits, so that
// translations mean nearly the same on both models.
const Eigen::Vector3d kPelvisOrigin(0.0, -0.22, 0.028);

// game_engine bone whose head is each SMPL joint, in SMPL order.
constexpr std::array<const char*, kNumJoints> kJointBones = {
    "pelvis",     "thigh_l",    "thigh_r",    "spine_01", "calf_l",      "calf_r",
    "spine_02",   "foot_l",     "foot_r",     "spine_03", "ball_l",      "ball_r",
    "neck_01",    "clavicle_l", "clavicle_r", "head",     "upperarm_l",  "upperarm_r",
    "lowerarm_l", "lowerarm_r", "hand_l",     "hand_r",   "middle_01_l", "middle_01_r"};

// The SMPL joint a rig bone's skinning weights go to.
int jointForBone(const std::string& bone) {
  for (int k = 0; k < kNumJoints; ++k) {
    if (bone == kJointBones[static_cast<std::size_t>(k)]) return k;
  }
  if (bone == "Root") return 0;
  const bool left = bone.size() > 2 && bone.substr(bone.size() - 2) == "_l";
  for (const char* finger : {"index_", "middle_", "ring_", "pinky_"}) {
    if (bone.rfind(finger, 0) == 0) return left ? 22 : 23;
  }
  if (bone.rfind("thumb_", 0) == 0) return left ? 20 : 21;
  return -1;
}

// Draws through hmr/core/random.h: the same bytes on every standard library.
class Uniform {
 public:
  explicit Uniform(unsigned seed) : engine_(seed) {}
  double operator()(double lo, double hi) { return uniformIn(engine_, lo, hi); }
  double normal(double mean, double sigma) { return mean + gaussian(engine_, sigma); }

 private:
  std::mt19937_64 engine_;
};

// MakeHuman's height modifier spans dwarfs to giants (about 1.2 m per unit); this spread, with
// the gender mix, gives adult standing heights of about 1.70 +- 0.09 m.
constexpr double kHeightMean = 0.53, kHeightSigma = 0.05;

struct MacroSettings {
  double gender = 0.5, age = 0.5, muscle = 0.5, weight = 0.5, height = 0.5, proportions = 0.5;
  std::array<double, 3> race = {1.0 / 3, 1.0 / 3, 1.0 / 3};  // african, asian, caucasian
};

// An adult population: both genders, about 21 to 66 years, varied build, height, proportions.
MacroSettings drawAdult(Uniform& u) {
  MacroSettings m;
  m.gender = u(0, 1) < 0.5 ? u(0.0, 0.1) : u(0.9, 1.0);
  m.age = u(0.44, 0.85);
  m.muscle = u(0.25, 0.75);
  m.weight = u(0.2, 0.8);
  m.height = std::clamp(u.normal(kHeightMean, kHeightSigma), 0.25, 0.85);
  m.proportions = u(0.4, 1.0);
  double sum = 0;
  for (double& r : m.race) sum += (r = u(0.05, 1.0));
  for (double& r : m.race) r /= sum;
  return m;
}

using Weighted = std::vector<std::pair<std::string, double>>;

// MakeHuman's macro-modifier weights: each variable splits between its named targets.
Weighted genderWeights(double g) {
  return {{"female", 1 - g}, {"male", g}};
}
Weighted ageWeights(double a) {
  if (a < 0.5) {
    const double young = std::max(0.0, (a - 0.1875) * 3.2);
    const double baby = std::max(0.0, 1 - a * 5.333);
    const double child = std::max(0.0, std::min(1.0, 5.333 * a) - young);
    return {{"baby", baby}, {"child", child}, {"young", young}};
  }
  const double old = std::max(0.0, a * 2 - 1);
  return {{"young", 1 - old}, {"old", old}};
}
Weighted threeWay(double v, const std::string& what) {
  const double lo = std::max(0.0, 1 - 2 * v), hi = std::max(0.0, 2 * v - 1);
  return {{"min" + what, lo}, {"average" + what, 1 - lo - hi}, {"max" + what, hi}};
}

class TargetMixer {
 public:
  TargetMixer(std::filesystem::path dir, Eigen::Index vertices)
      : dir_(std::move(dir)), vertices_(vertices) {}

  // Offsets (MakeHuman units) of all base vertices for one macro setting.
  Points3 offsets(const MacroSettings& m) {
    Points3 out = Points3::Zero(vertices_, 3);
    const std::array<const char*, 3> races = {"african", "asian", "caucasian"};
    for (const auto& [g, wg] : genderWeights(m.gender)) {
      for (const auto& [a, wa] : ageWeights(m.age)) {
        for (std::size_t r = 0; r < 3; ++r)
          add(out, fmt::format("{}-{}-{}", races[r], g, a), m.race[r] * wg * wa);
        for (const auto& [mu, wm] : threeWay(m.muscle, "muscle")) {
          for (const auto& [we, ww] : threeWay(m.weight, "weight")) {
            const double base = wg * wa * wm * ww;
            const std::string stem = fmt::format("{}-{}-{}-{}", g, a, mu, we);
            add(out, "universal-" + stem, base);
            add(out, "height/" + stem + "-minheight", base * std::max(0.0, 1 - 2 * m.height));
            add(out, "height/" + stem + "-maxheight", base * std::max(0.0, 2 * m.height - 1));
            add(out, "proportions/" + stem + "-uncommonproportions",
                base * std::max(0.0, 1 - 2 * m.proportions));
            add(out, "proportions/" + stem + "-idealproportions",
                base * std::max(0.0, 2 * m.proportions - 1));
          }
        }
      }
    }
    return out;
  }

 private:
  void add(Points3& out, const std::string& name, double weight) {
    if (weight < 1e-9) return;
    auto it = cache_.find(name);
    if (it == cache_.end()) {
      const std::filesystem::path path = dir_ / (name + ".target.gz");
      std::error_code ec;
      if (!std::filesystem::is_regular_file(path, ec)) {
        throw InputError(fmt::format(
            "MakeHuman assets are incomplete: shape target '{}' is missing", path.string()));
      }
      it = cache_.emplace(name, detail::readShapeTarget(path)).first;
    }
    const ShapeTarget& t = it->second;
    for (std::size_t i = 0; i < t.vertex.size(); ++i) {
      if (t.vertex[i] >= vertices_) {
        throw InputError(fmt::format("{}: vertex {} is beyond the base mesh", name, t.vertex[i]));
      }
      out.row(t.vertex[i]) += weight * t.offset[i].transpose();
    }
  }

  std::filesystem::path dir_;
  Eigen::Index vertices_;
  std::map<std::string, ShapeTarget> cache_;
};

Faces3 triangulateQuads(const std::vector<std::array<int, 4>>& quads, const Points3& v) {
  Faces3 f(static_cast<Eigen::Index>(2 * quads.size()), 3);
  for (std::size_t i = 0; i < quads.size(); ++i) {
    const auto& q = quads[i];
    const double d02 = (v.row(q[0]) - v.row(q[2])).squaredNorm();
    const double d13 = (v.row(q[1]) - v.row(q[3])).squaredNorm();
    const auto r = static_cast<Eigen::Index>(2 * i);
    if (d02 <= d13) {
      f.row(r) << q[0], q[1], q[2];
      f.row(r + 1) << q[0], q[2], q[3];
    } else {
      f.row(r) << q[0], q[1], q[3];
      f.row(r + 1) << q[1], q[2], q[3];
    }
  }
  return f;
}

// The rest-pose change from MakeHuman's A-pose to SMPL's T-pose as local joint rotations:
// arms along +-x with straight elbows and wrists, legs straight down with the feet kept level.
std::array<Eigen::Matrix3d, kNumJoints> tPoseRotations(const JointPositions& j) {
  std::array<Eigen::Matrix3d, kNumJoints> global;
  global.fill(Eigen::Matrix3d::Identity());
  auto dir = [&](int a, int b) {
    return Eigen::Vector3d((j.row(b) - j.row(a)).transpose().normalized());
  };
  // Left side; the right side is its mirror image.
  const Eigen::Vector3d out_left(1, 0, 0), down(0, -1, 0);
  global[16] = rotationBetween(dir(16, 18), out_left);
  global[18] = rotationBetween(global[16] * dir(18, 20), out_left) * global[16];
  global[20] = rotationBetween(global[18] * dir(20, 22), out_left) * global[18];
  global[22] = global[20];
  global[1] = rotationBetween(dir(1, 4), down);
  global[4] = rotationBetween(global[1] * dir(4, 7), down) * global[1];
  const Eigen::Matrix3d mirror = Eigen::Vector3d(-1, 1, 1).asDiagonal();
  for (const int k : {16, 18, 20, 22, 1, 4}) {
    global[static_cast<std::size_t>(kMirrorJoint[static_cast<std::size_t>(k)])] =
        mirror * global[static_cast<std::size_t>(k)] * mirror;
  }
  return localFromGlobal(kSmplParents, global);
}

JointPositions jointsFromCubes(const Points3& all,
                               const std::array<std::vector<int>, kNumJoints>& cubes) {
  JointPositions j;
  for (int k = 0; k < kNumJoints; ++k) {
    Eigen::RowVector3d sum = Eigen::RowVector3d::Zero();
    for (const int v : cubes[static_cast<std::size_t>(k)]) sum += all.row(v);
    j.row(k) = sum / static_cast<double>(cubes[static_cast<std::size_t>(k)].size());
  }
  return j;
}

struct Sample {
  Points3 vertices;  // T-pose, kept vertices, metres
  JointPositions joints;
};

Sample mirrored(const Sample& s, const std::vector<int>& mirror) {
  Sample m;
  m.vertices.resize(s.vertices.rows(), 3);
  for (Eigen::Index i = 0; i < s.vertices.rows(); ++i) {
    m.vertices.row(i) = s.vertices.row(mirror[static_cast<std::size_t>(i)]);
    m.vertices(i, 0) = -m.vertices(i, 0);
  }
  for (int k = 0; k < kNumJoints; ++k) {
    m.joints.row(k) = s.joints.row(kMirrorJoint[static_cast<std::size_t>(k)]);
    m.joints(k, 0) = -m.joints(k, 0);
  }
  return m;
}

// Sparse convex regressor rows fitted to the joints of all samples.
SparseRow fitJointRegressor(const std::vector<Sample>& samples, const Points3& mean,
                            const JointPositions& mean_joints, const SparseRow& weights,
                            const std::vector<int>& mirror, OpenBodyReport& rep) {
  const Eigen::Index v = mean.rows();
  std::array<Eigen::VectorXd, kNumJoints> rows;
  std::array<std::vector<int>, kNumJoints> cols;
  for (int k = 0; k < kNumJoints; ++k) {
    const int mk = kMirrorJoint[static_cast<std::size_t>(k)];
    if (mk < k) continue;  // right joints: mirrored below
    const Eigen::RowVector3d c = mean_joints.row(k);
    const Eigen::VectorXd dist = (mean.rowwise() - c).rowwise().norm();
    // Candidates surround the joint: vertices of the two body parts that meet there (skinned to
    // the joint or its parent), within 15 cm of the nearest surface point. MakeHuman's weight and
    // muscle targets move the flesh but not the joint cubes, so a one-sided patch cannot follow.
    const int parent = std::max(0, kSmplParents[static_cast<std::size_t>(k)]);
    const double radius = dist.minCoeff() + 0.15;
    std::vector<int> cand;
    for (Eigen::Index i = 0; i < v; ++i) {
      if (dist[i] <= radius && (weights.coeff(i, k) >= 0.1 || weights.coeff(i, parent) >= 0.1))
        cand.push_back(static_cast<int>(i));
    }
    std::sort(cand.begin(), cand.end(),
              [&](int a, int b) { return dist[a] < dist[b] || (dist[a] == dist[b] && a < b); });
    if (cand.size() > 600) cand.resize(600);
    std::sort(cand.begin(), cand.end());
    const auto n = static_cast<Eigen::Index>(cand.size());
    const auto m = static_cast<Eigen::Index>(3 * samples.size());
    Eigen::MatrixXd a(m + 1, n);
    Eigen::VectorXd b(m + 1);
    for (std::size_t s = 0; s < samples.size(); ++s) {
      for (Eigen::Index d = 0; d < 3; ++d) {
        const Eigen::Index r = static_cast<Eigen::Index>(3 * s) + d;
        for (Eigen::Index q = 0; q < n; ++q)
          a(r, q) = samples[s].vertices(cand[static_cast<std::size_t>(q)], d) - c[d];
        b[r] = samples[s].joints(k, d) - c[d];
      }
    }
    const double mu = 10.0 * std::sqrt(static_cast<double>(m));  // sum-to-one as a heavy row
    a.row(m).setConstant(mu);
    b[m] = mu;
    Eigen::VectorXd w = detail::solveNnls(a, b);
    w /= w.sum();
    rows[static_cast<std::size_t>(k)] = w;
    cols[static_cast<std::size_t>(k)] = cand;
  }
  std::vector<Eigen::Triplet<double>> t;
  for (int k = 0; k < kNumJoints; ++k) {
    const int mk = kMirrorJoint[static_cast<std::size_t>(k)];
    const int src = std::min(k, mk);
    const auto& w = rows[static_cast<std::size_t>(src)];
    const auto& c = cols[static_cast<std::size_t>(src)];
    for (std::size_t q = 0; q < c.size(); ++q) {
      if (w[static_cast<Eigen::Index>(q)] <= 0) continue;
      const double value = w[static_cast<Eigen::Index>(q)];
      if (mk == k) {  // centre joint: symmetrise
        t.emplace_back(k, c[q], 0.5 * value);
        t.emplace_back(k, mirror[static_cast<std::size_t>(c[q])], 0.5 * value);
      } else {
        t.emplace_back(k, k == src ? c[q] : mirror[static_cast<std::size_t>(c[q])], value);
      }
    }
  }
  SparseRow reg(kNumJoints, v);
  reg.setFromTriplets(t.begin(), t.end());
  double sum2 = 0, worst = 0;
  std::array<double, kNumJoints> joint_sum2{};
  for (const Sample& s : samples) {
    const JointPositions j = reg * s.vertices;
    for (int k = 0; k < kNumJoints; ++k) {
      const double e = (j.row(k) - s.joints.row(k)).norm();
      sum2 += e * e;
      joint_sum2[static_cast<std::size_t>(k)] += e * e;
      worst = std::max(worst, e);
    }
  }
  const auto n = static_cast<double>(samples.size());
  rep.regressor_rms_mm = 1000 * std::sqrt(sum2 / (n * kNumJoints));
  rep.regressor_max_mm = 1000 * worst;
  for (int k = 0; k < kNumJoints; ++k) {
    rep.regressor_joint_rms_mm[static_cast<std::size_t>(k)] =
        1000 * std::sqrt(joint_sum2[static_cast<std::size_t>(k)] / n);
  }
  return reg;
}

bool report(const ProgressCallback& progress, std::size_t done, std::size_t total,
            const char* stage) {
  if (progress && !progress(Progress{done, total, stage})) throw Error("OpenBody build cancelled");
  return true;
}

}  // namespace

BodyModelData buildOpenBody(const OpenBodyOptions& options, OpenBodyReport* out_report,
                            const ProgressCallback& progress) {
  requireValid(options.Check(), "OpenBody options");
  const auto start = std::chrono::steady_clock::now();
  OpenBodyReport rep;
  report(progress, 0, 1, "reading MakeHuman assets");
  const MakeHumanAssets assets = detail::loadMakeHumanAssets(options.assets_dir);
  const int nb = assets.body_vertices;
  rep.input_vertices = nb;

  // 1. Triangulate and reduce the body group.
  report(progress, 0, 1, "reducing the mesh");
  const Points3 body = assets.base.topRows(nb);
  std::vector<int> body_mirror(assets.mirror.begin(), assets.mirror.begin() + nb);
  for (const int m : body_mirror) {
    if (m >= nb) throw InputError("hm08.mirror maps a body vertex outside the body group");
  }
  DecimateOptions dec_options;
  dec_options.target_vertices = options.target_vertices;
  const DecimateResult dec =
      decimateMesh(body, triangulateQuads(assets.body_quads, body), body_mirror, dec_options);
  const auto kept_count = static_cast<Eigen::Index>(dec.kept.size());
  std::vector<int> new_index(static_cast<std::size_t>(nb), -1);
  for (std::size_t i = 0; i < dec.kept.size(); ++i)
    new_index[static_cast<std::size_t>(dec.kept[i])] = static_cast<int>(i);
  std::vector<int> mirror(dec.kept.size());
  for (std::size_t i = 0; i < dec.kept.size(); ++i) {
    mirror[i] =
        new_index[static_cast<std::size_t>(body_mirror[static_cast<std::size_t>(dec.kept[i])])];
    check(mirror[i] >= 0, "the reduced vertex set is not closed under the mirror map");
  }

  // 2. Skinning weights and joint cubes.
  std::vector<Eigen::Triplet<double>> wt;
  for (const auto& [bone, list] : assets.bone_weights) {
    const int joint = jointForBone(bone);
    if (joint < 0)
      throw InputError(fmt::format("weights.game_engine.json: unknown bone '{}'", bone));
    for (const auto& [vertex, w] : list) {
      if (vertex < nb && new_index[static_cast<std::size_t>(vertex)] >= 0 && w > 0) {
        wt.emplace_back(new_index[static_cast<std::size_t>(vertex)], joint, w);
      }
    }
  }
  SparseRow weights(kept_count, kNumJoints);
  weights.setFromTriplets(wt.begin(), wt.end());
  for (Eigen::Index i = 0; i < kept_count; ++i) {
    const double sum = weights.row(i).sum();
    if (sum <= 0)
      throw InputError(fmt::format("weights.game_engine.json: body vertex {} has no weight",
                                   dec.kept[static_cast<std::size_t>(i)]));
    weights.row(i) /= sum;
  }
  weights.prune(1e-6, 1.0);
  for (Eigen::Index i = 0; i < kept_count; ++i) weights.row(i) /= weights.row(i).sum();
  std::array<std::vector<int>, kNumJoints> cubes;
  for (int k = 0; k < kNumJoints; ++k) {
    for (const auto& b : assets.bones) {
      if (b.name == kJointBones[static_cast<std::size_t>(k)])
        cubes[static_cast<std::size_t>(k)] = b.head_vertices;
    }
    if (cubes[static_cast<std::size_t>(k)].empty()) {
      throw InputError(fmt::format("rig.game_engine.json: bone '{}' is missing",
                                   kJointBones[static_cast<std::size_t>(k)]));
    }
  }

  // 3. The T-pose, from the base shape.
  const auto t_pose = tPoseRotations(kMetresPerUnit * jointsFromCubes(assets.base, cubes));
  auto toTPose = [&](const Points3& all_units) {
    Sample s;
    const Points3 all = kMetresPerUnit * all_units;
    const JointPositions a_joints = jointsFromCubes(all, cubes);
    Points3 kept(kept_count, 3);
    for (Eigen::Index i = 0; i < kept_count; ++i)
      kept.row(i) = all.row(dec.kept[static_cast<std::size_t>(i)]);
    const PosedSkeleton skeleton = poseSkeleton(kSmplParents, a_joints, t_pose);
    s.vertices = skinVertices(kept, weights, skeleton);
    s.joints = skeleton.joints;
    return s;
  };

  // 4. Shape samples, mirror-augmented.
  TargetMixer mixer(assets.root / "targets/macrodetails", assets.base.rows());
  Uniform uniform(options.seed);
  std::vector<Sample> samples;
  const auto n_samples = static_cast<std::size_t>(options.shape_samples);
  for (std::size_t s = 0; s < n_samples; ++s) {
    report(progress, s, n_samples, "sampling body shapes");
    const MacroSettings m = drawAdult(uniform);
    samples.push_back(toTPose(assets.base + mixer.offsets(m)));
    samples.push_back(mirrored(samples.back(), mirror));
  }
  report(progress, n_samples, n_samples, "sampling body shapes");

  report(progress, 0, 1, "shape PCA and joint regressor");
  const auto rows = static_cast<Eigen::Index>(samples.size());
  Eigen::MatrixXd x(rows, 3 * kept_count);
  for (Eigen::Index s = 0; s < rows; ++s) {
    x.row(s) = Eigen::Map<const Eigen::RowVectorXd>(
        samples[static_cast<std::size_t>(s)].vertices.data(), 3 * kept_count);
  }
  const Eigen::RowVectorXd mean = x.colwise().mean();
  x.rowwise() -= mean;
  const Eigen::MatrixXd gram = x * x.transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(gram);
  const Eigen::VectorXd lambda = eig.eigenvalues().cwiseMax(0.0);  // ascending
  Eigen::MatrixXd shapedirs(3 * kept_count, 10);
  for (int k = 0; k < 10; ++k) {
    const Eigen::Index idx = rows - 1 - k;
    Eigen::VectorXd dir = x.transpose() * eig.eigenvectors().col(idx);
    dir /= dir.norm();
    Eigen::Index big = 0;
    dir.cwiseAbs().maxCoeff(&big);
    if (dir[big] < 0) dir = -dir;  // a fixed sign convention
    shapedirs.col(k) = std::sqrt(lambda[idx] / static_cast<double>(rows - 1)) * dir;
  }
  {
    Eigen::VectorXd heights(rows);
    for (Eigen::Index s = 0; s < rows; ++s)
      heights[s] = standingHeight(samples[static_cast<std::size_t>(s)].vertices);
    rep.sample_height_mean_m = heights.mean();
    rep.sample_height_std_m = std::sqrt((heights.array() - heights.mean()).square().mean());
  }
  rep.shape_variance_kept = lambda.tail(10).sum() / std::max(lambda.sum(), 1e-30);
  Points3 v_template = Eigen::Map<const Points3>(mean.data(), kept_count, 3);

  // 5. Joint regressor, then move the origin to SMPL's pelvis location.
  JointPositions mean_joints = JointPositions::Zero();
  for (const Sample& s : samples) mean_joints += s.joints / static_cast<double>(samples.size());
  SparseRow regressor = fitJointRegressor(samples, v_template, mean_joints, weights, mirror, rep);
  const Eigen::RowVector3d shift = kPelvisOrigin.transpose() - (regressor * v_template).row(0);
  v_template.rowwise() += shift;

  BodyModelData d;
  d.name = "OpenBody";
  d.v_template = v_template;
  d.faces = dec.faces;
  d.shapedirs = shapedirs;
  d.j_regressor = regressor;
  d.weights = weights;
  d.mirror = mirror;
  report(progress, 0, 1, "vertex hierarchy");
  d.hierarchy = MeshHierarchy::build(static_cast<int>(kept_count), d.faces);

  rep.vertices = static_cast<int>(kept_count);
  rep.faces = static_cast<int>(d.faces.rows());
  rep.min_triangle_quality = 1;
  double sum_q = 0;
  for (Eigen::Index f = 0; f < d.faces.rows(); ++f) {
    const double q = triangleQuality(v_template.row(d.faces(f, 0)), v_template.row(d.faces(f, 1)),
                                     v_template.row(d.faces(f, 2)));
    rep.min_triangle_quality = std::min(rep.min_triangle_quality, q);
    sum_q += q;
  }
  rep.mean_triangle_quality = sum_q / static_cast<double>(d.faces.rows());
  rep.mean_height_m = standingHeight(v_template);
  rep.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  report(progress, 1, 1, "vertex hierarchy");
  if (out_report != nullptr) *out_report = rep;
  return d;
}

}  // namespace hmr
