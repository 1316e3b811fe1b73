#include "hmr/scene/verify.h"

#include <fmt/format.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <nlohmann/json.hpp>

#include "hmr/core/error.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

constexpr int kBands = 5;
constexpr const char* kFormat = "hmr-person-verifier";

double sigmoid(double x) {
  return 1 / (1 + std::exp(-x));
}

std::vector<double> numbers(const nlohmann::json& j, const char* key, std::size_t n,
                            const std::string& what) {
  if (!j.contains(key) || !j[key].is_array() || j[key].size() != n)
    throw InputError(fmt::format("{}: key '{}' needs {} numbers", what, key, n));
  std::vector<double> out;
  for (const auto& v : j[key]) {
    if (!v.is_number() || !std::isfinite(v.get<double>()))
      throw InputError(
          fmt::format("{}: key '{}' holds a value that is not a finite number", what, key));
    out.push_back(v.get<double>());
  }
  return out;
}

}  // namespace

const std::array<const char*, kVerifierFeatures>& verifierFeatureNames() {
  static const std::array<const char*, kVerifierFeatures> names = {
      "top_m",          "extent_m",       "bottom_m",       "length_m",       "width_m",
      "log_points",     "log_distance",   "linearity",      "planarity",      "scatter",
      "verticality",    "band1_spread_m", "band2_spread_m", "band3_spread_m", "band4_spread_m",
      "band5_spread_m", "band1_share",    "band2_share",    "band3_share",    "band4_share",
      "band5_share",    "depth_spread_m", "top_spread_m"};
  return names;
}

VerifierFeatures verifierFeatures(const PointCloud& cloud, const PersonCandidate& c) {
  VerifierFeatures f{};
  if (c.indices.empty()) return f;
  const auto n = static_cast<double>(c.indices.size());
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  double zmin = 1e30, zmax = -1e30;
  for (const int i : c.indices) {
    const Eigen::Vector3d p = cloud.points[static_cast<std::size_t>(i)].cast<double>();
    mean += p;
    zmin = std::min(zmin, p.z());
    zmax = std::max(zmax, p.z());
  }
  mean /= n;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const int i : c.indices) {
    const Eigen::Vector3d d = cloud.points[static_cast<std::size_t>(i)].cast<double>() - mean;
    cov += d * d.transpose();
  }
  cov /= n;
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);
  const Eigen::Vector3d l = eig.eigenvalues().cwiseMax(0).cwiseSqrt();  // ascending
  const double l1 = std::max(l(2), 1e-6);
  f[0] = zmax - c.ground_z;
  f[1] = zmax - zmin;
  f[2] = zmin - c.ground_z;
  f[3] = c.box.size.x();
  f[4] = c.box.size.y();
  f[5] = std::log(n);
  f[6] = std::log(std::max(c.distance, 1.0));
  f[7] = (l(2) - l(1)) / l1;
  f[8] = (l(1) - l(0)) / l1;
  f[9] = l(0) / l1;
  f[10] = std::abs(eig.eigenvectors().col(2).z());
  // Per fifth of the height: the horizontal spread (diagonal of the band's footprint) and the
  // share of the points.
  const double height = std::max(zmax - zmin, 1e-3);
  std::array<Eigen::Vector2d, kBands> lo, hi;
  std::array<int, kBands> count{};
  lo.fill(Eigen::Vector2d::Constant(1e30));
  hi.fill(Eigen::Vector2d::Constant(-1e30));
  const Eigen::Vector2d major(std::cos(c.box.yaw), std::sin(c.box.yaw)),
      minor(-major.y(), major.x());
  const Eigen::Vector2d ray = mean.head<2>().norm() > 1e-6
                                  ? Eigen::Vector2d(mean.head<2>().normalized())
                                  : Eigen::Vector2d::UnitX();
  double depth_sum = 0, depth_sq = 0;
  for (const int i : c.indices) {
    const Eigen::Vector3d p = cloud.points[static_cast<std::size_t>(i)].cast<double>();
    const int b = std::clamp(static_cast<int>((p.z() - zmin) / height * kBands), 0, kBands - 1);
    const Eigen::Vector2d q(p.head<2>().dot(major), p.head<2>().dot(minor));
    lo[static_cast<std::size_t>(b)] = lo[static_cast<std::size_t>(b)].cwiseMin(q);
    hi[static_cast<std::size_t>(b)] = hi[static_cast<std::size_t>(b)].cwiseMax(q);
    ++count[static_cast<std::size_t>(b)];
    const double depth = p.head<2>().dot(ray);
    depth_sum += depth;
    depth_sq += depth * depth;
  }
  for (std::size_t b = 0; b < kBands; ++b) {
    f[11 + b] = count[b] > 0 ? (hi[b] - lo[b]).norm() : 0;
    f[16 + b] = count[b] / n;
  }
  f[21] = std::sqrt(std::max(0.0, depth_sq / n - std::pow(depth_sum / n, 2)));
  // The top tenth of the height: a person's head (about 0.2 m), a post's tip, a trunk's cut.
  Eigen::Vector2d top_lo = Eigen::Vector2d::Constant(1e30), top_hi = -top_lo;
  for (const int i : c.indices) {
    const Eigen::Vector3d p = cloud.points[static_cast<std::size_t>(i)].cast<double>();
    if (p.z() < zmax - 0.1 * height) continue;
    const Eigen::Vector2d q(p.head<2>().dot(major), p.head<2>().dot(minor));
    top_lo = top_lo.cwiseMin(q);
    top_hi = top_hi.cwiseMax(q);
  }
  f[22] = (top_hi - top_lo).norm();
  return f;
}

std::array<double, PersonVerifier::kTerms> PersonVerifier::terms(const VerifierFeatures& f) const {
  std::array<double, kTerms> t{};
  for (int k = 0; k < kVerifierFeatures; ++k) {
    const auto i = static_cast<std::size_t>(k);
    const double z = std::clamp((f[i] - mean_[i]) / scale_[i], -8.0, 8.0);
    t[i] = z;
    t[i + kVerifierFeatures] = z * z;
  }
  return t;
}

std::array<double, kVerifierFeatures> PersonVerifier::normalised(const VerifierFeatures& f) const {
  std::array<double, kVerifierFeatures> z{};
  const auto t = terms(f);
  std::copy_n(t.begin(), kVerifierFeatures, z.begin());
  return z;
}

Eigen::MatrixXf personNetInput(const PointCloud& cloud, const PersonCandidate& c, int n) {
  Eigen::MatrixXf out = Eigen::MatrixXf::Zero(n, 3);
  if (c.indices.empty() || n <= 0) return out;
  const Eigen::Vector2d centre = c.box.center.head<2>();
  const double angle = centre.norm() > 1e-6 ? std::atan2(centre.y(), centre.x()) : 0.0;
  const double cs = std::cos(angle), sn = std::sin(angle);
  const auto m = c.indices.size();
  for (int k = 0; k < n; ++k) {
    // Every point once before any twice; evenly spread when there are more than n.
    const std::size_t i = m >= static_cast<std::size_t>(n)
                              ? static_cast<std::size_t>(k) * m / static_cast<std::size_t>(n)
                              : static_cast<std::size_t>(k) % m;
    const Eigen::Vector3d p = cloud.points[static_cast<std::size_t>(c.indices[i])].cast<double>();
    const Eigen::Vector2d d = p.head<2>() - centre;
    out(k, 0) = static_cast<float>(cs * d.x() + sn * d.y());  // away from the sensor
    out(k, 1) = static_cast<float>(-sn * d.x() + cs * d.y());
    out(k, 2) = static_cast<float>(p.z() - c.ground_z);
  }
  return out;
}

double PersonVerifier::score(const PointCloud& cloud, const PersonCandidate& c) const {
  const VerifierFeatures f = verifierFeatures(cloud, c);
  return learned() ? score(f, personNetInput(cloud, c, net_points_)) : score(f);
}

double PersonVerifier::score(const VerifierFeatures& f, const Eigen::MatrixXf& net_input) const {
  if (!learned() || net_input.rows() != net_points_ || net_input.cols() != 3)
    throw InvariantError("PersonVerifier::score: no point network, or an input of another size");
  Eigen::MatrixXf h = net_input;  // points x channels
  for (const Layer& l : point_layers_)
    h = ((h * l.weight.transpose()).rowwise() + l.bias.transpose()).cwiseMax(0.0f);
  const Eigen::VectorXf pooled = h.colwise().maxCoeff().transpose();
  const auto z = normalised(f);
  Eigen::VectorXf x(pooled.size() + kVerifierFeatures);
  x << pooled, Eigen::Map<const Eigen::ArrayXd>(z.data(), kVerifierFeatures).cast<float>().matrix();
  for (std::size_t k = 0; k < head_layers_.size(); ++k) {
    x = head_layers_[k].weight * x + head_layers_[k].bias;
    if (k + 1 < head_layers_.size()) x = x.cwiseMax(0.0f);
  }
  return sigmoid(static_cast<double>(x(0)) / temperature_);
}

double PersonVerifier::score(const VerifierFeatures& f) const {
  const auto t = terms(f);
  double s = bias_;
  for (std::size_t k = 0; k < t.size(); ++k) s += weights_[k] * t[k];
  return sigmoid(s);
}

PersonVerifier PersonVerifier::train(const std::vector<VerifierFeatures>& rows,
                                     const std::vector<int>& labels, double l2) {
  if (rows.size() != labels.size()) throw InvariantError("PersonVerifier::train: rows != labels");
  const auto positives = std::count(labels.begin(), labels.end(), 1);
  if (positives == 0 || positives == static_cast<std::ptrdiff_t>(labels.size()))
    throw InputError(fmt::format("verifier training needs persons and non-persons; found {} of {}",
                                 positives, labels.size()));
  PersonVerifier v;
  const auto n = static_cast<double>(rows.size());
  for (int k = 0; k < kVerifierFeatures; ++k) {
    const auto i = static_cast<std::size_t>(k);
    double s = 0, s2 = 0;
    for (const auto& r : rows) {
      s += r[i];
      s2 += r[i] * r[i];
    }
    v.mean_[i] = s / n;
    v.scale_[i] = std::max(std::sqrt(std::max(0.0, s2 / n - v.mean_[i] * v.mean_[i])), 1e-6);
  }
  constexpr int kDim = kTerms + 1;  // bias last
  Eigen::MatrixXd x(static_cast<Eigen::Index>(rows.size()), kDim);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    const auto t = v.terms(rows[r]);
    for (int k = 0; k < kTerms; ++k)
      x(static_cast<Eigen::Index>(r), k) = t[static_cast<std::size_t>(k)];
    x(static_cast<Eigen::Index>(r), kTerms) = 1;
  }
  Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
  for (std::size_t r = 0; r < labels.size(); ++r) y(static_cast<Eigen::Index>(r)) = labels[r];
  // Each class weighs as much as the other (street scenes hold more clutter than people).
  const double w_pos = 0.5 * n / static_cast<double>(positives),
               w_neg = 0.5 * n / (n - static_cast<double>(positives));
  Eigen::VectorXd w_row = y.unaryExpr([&](double t) { return t > 0.5 ? w_pos : w_neg; });
  Eigen::VectorXd beta = Eigen::VectorXd::Zero(kDim);
  Eigen::MatrixXd reg = Eigen::MatrixXd::Identity(kDim, kDim) * l2 * n;
  reg(kTerms, kTerms) = 0;
  for (int it = 0; it < 50; ++it) {
    const Eigen::VectorXd p = (x * beta).unaryExpr([](double s) { return sigmoid(s); });
    const Eigen::VectorXd g = x.transpose() * (w_row.cwiseProduct(p - y)) + reg * beta;
    const Eigen::VectorXd h_diag = w_row.cwiseProduct(p.cwiseProduct((1 - p.array()).matrix()));
    const Eigen::MatrixXd h = x.transpose() * h_diag.asDiagonal() * x + reg;
    const Eigen::VectorXd step = h.ldlt().solve(g);
    beta -= step;
    if (step.norm() < 1e-8) break;
  }
  for (int k = 0; k < kTerms; ++k) v.weights_[static_cast<std::size_t>(k)] = beta(k);
  v.bias_ = beta(kTerms);
  return v;
}

namespace {

std::vector<PersonVerifier::Layer> layersFromJson(const nlohmann::json& list, std::size_t in,
                                                  const std::string& what, bool last_is_logit,
                                                  std::size_t* out_width) {
  if (!list.is_array() || list.empty())
    throw InputError(fmt::format("{}: needs a non-empty array of layers", what));
  std::vector<PersonVerifier::Layer> layers;
  for (std::size_t k = 0; k < list.size(); ++k) {
    const std::string where = fmt::format("{}[{}]", what, k);
    const nlohmann::json& w = list[k].at("weight");
    const nlohmann::json& b = list[k].at("bias");
    if (!w.is_array() || w.empty() || !b.is_array() || b.size() != w.size())
      throw InputError(fmt::format("{}: 'weight' (out x in) and 'bias' (out) disagree", where));
    PersonVerifier::Layer l;
    l.weight.resize(static_cast<Eigen::Index>(w.size()), static_cast<Eigen::Index>(in));
    l.bias.resize(static_cast<Eigen::Index>(b.size()));
    for (std::size_t r = 0; r < w.size(); ++r) {
      if (!w[r].is_array() || w[r].size() != in)
        throw InputError(
            fmt::format("{}: weight row {} needs {} numbers (the layer's input)", where, r, in));
      for (std::size_t c = 0; c < in; ++c) {
        const double v = w[r][c].get<double>();
        if (!std::isfinite(v)) throw InputError(fmt::format("{}: weight is not finite", where));
        l.weight(static_cast<Eigen::Index>(r), static_cast<Eigen::Index>(c)) =
            static_cast<float>(v);
      }
      const double v = b[r].get<double>();
      if (!std::isfinite(v)) throw InputError(fmt::format("{}: bias is not finite", where));
      l.bias(static_cast<Eigen::Index>(r)) = static_cast<float>(v);
    }
    in = w.size();
    layers.push_back(std::move(l));
  }
  if (last_is_logit && in != 1)
    throw InputError(fmt::format("{}: the last layer must give one logit, not {}", what, in));
  if (out_width != nullptr) *out_width = in;
  return layers;
}

nlohmann::json layersToJson(const std::vector<PersonVerifier::Layer>& layers) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& l : layers) {
    nlohmann::json w = nlohmann::json::array();
    for (Eigen::Index r = 0; r < l.weight.rows(); ++r) {
      std::vector<float> row(l.weight.cols());
      for (Eigen::Index c = 0; c < l.weight.cols(); ++c)
        row[static_cast<std::size_t>(c)] = l.weight(r, c);
      w.push_back(row);
    }
    list.push_back({{"weight", w},
                    {"bias", std::vector<float>(l.bias.data(), l.bias.data() + l.bias.size())}});
  }
  return list;
}

}  // namespace

void PersonVerifier::setPointNet(const nlohmann::json& j, const std::string& what) {
  withJsonErrors(what, [&] {
    if (!j.is_object()) throw InputError(what + ": not a JSON object");
    rejectUnknownKeys(j, {"points", "point_layers", "head_layers", "temperature"}, what);
    const int points = jsonInt(j, "points", 0, what);
    if (points < 1 || points > 4096)
      throw InputError(
          fmt::format("{}: key 'points' must lie in [1, 4096] (got {})", what, points));
    std::size_t width = 0;
    auto point_layers =
        layersFromJson(j.at("point_layers"), 3, what + ": point_layers", false, &width);
    auto head_layers = layersFromJson(j.at("head_layers"), width + kVerifierFeatures,
                                      what + ": head_layers", true, nullptr);
    const double t = j.at("temperature").get<double>();
    if (!(t > 0.01 && t < 100))
      throw InputError(fmt::format("{}: key 'temperature' must lie in (0.01, 100)", what));
    point_layers_ = std::move(point_layers);
    head_layers_ = std::move(head_layers);
    temperature_ = t;
    net_points_ = points;
  });
}

nlohmann::json PersonVerifier::toJson() const {
  nlohmann::json j;
  j["format"] = kFormat;
  j["version"] = learned() ? 2 : 1;
  j["features"] = verifierFeatureNames();
  j["mean"] = mean_;
  j["scale"] = scale_;
  j["weights"] = weights_;
  j["bias"] = bias_;
  if (learned())
    j["point_net"] = {{"points", net_points_},
                      {"point_layers", layersToJson(point_layers_)},
                      {"head_layers", layersToJson(head_layers_)},
                      {"temperature", temperature_}};
  return j;
}

PersonVerifier PersonVerifier::fromJson(const nlohmann::json& j, const std::string& what) {
  PersonVerifier v;
  withJsonErrors(what, [&] {
    if (!j.is_object()) throw InputError(fmt::format("{}: not a JSON object", what));
    rejectUnknownKeys(j,
                      {"format", "version", "features", "mean", "scale", "weights", "bias",
                       "point_net", "trained_on"},
                      what);
    if (j.value("format", std::string()) != kFormat)
      throw InputError(fmt::format("{}: key 'format' must be '{}'", what, kFormat));
    const int version = jsonInt(j, "version", 0, what);
    if (version != 1 && version != 2)
      throw InputError(
          fmt::format("{}: unsupported version (this build reads versions 1 and 2)", what));
    if ((version == 2) != j.contains("point_net"))
      throw InputError(fmt::format("{}: version 2 and key 'point_net' go together", what));
    const auto& names = verifierFeatureNames();
    if (!j.contains("features") || j["features"] != nlohmann::json(names))
      throw InputError(
          fmt::format("{}: key 'features' must list this build's {} features ({}, ...)", what,
                      kVerifierFeatures, names[0]));
    const auto mean = numbers(j, "mean", kVerifierFeatures, what),
               scale = numbers(j, "scale", kVerifierFeatures, what),
               weights = numbers(j, "weights", kTerms, what);
    for (std::size_t k = 0; k < mean.size(); ++k) {
      if (scale[k] <= 0) throw InputError(fmt::format("{}: key 'scale' must be positive", what));
      v.mean_[k] = mean[k];
      v.scale_[k] = scale[k];
    }
    std::copy(weights.begin(), weights.end(), v.weights_.begin());
    if (!j.contains("bias") || !j["bias"].is_number())
      throw InputError(fmt::format("{}: key 'bias' needs a number", what));
    v.bias_ = j["bias"].get<double>();
    if (version == 2) v.setPointNet(j["point_net"], what + ": point_net");
  });
  return v;
}

PersonVerifier PersonVerifier::load(const std::filesystem::path& file) {
  return fromJson(readJsonFile(file), file.string());
}

void PersonVerifier::save(const std::filesystem::path& file,
                          const nlohmann::json& trained_on) const {
  nlohmann::json j = toJson();
  j["trained_on"] = trained_on;
  writeJsonFile(file, j);
}

void scoreCandidates(const PointCloud& cloud, const PersonVerifier& verifier, Localization& found) {
  for (PersonCandidate& c : found.persons) c.verifier_score = verifier.score(cloud, c);
}

}  // namespace hmr
