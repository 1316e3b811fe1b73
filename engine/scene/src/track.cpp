#include "hmr/scene/track.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <set>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"
#include "hmr/scene/batch.h"
#include "hmr/solve/mesh_ik.h"

namespace hmr {

std::string TrackOptions::Check() const {
  return OptionCheck()
      .require(frame_time_s > 0 && frame_time_s <= 10, "frame_time_s", "lie in (0, 10]",
               frame_time_s)
      .require(gate_m > 0, "gate_m", "be > 0", gate_m)
      .require(acceleration_sigma > 0, "acceleration_sigma", "be > 0", acceleration_sigma)
      .require(measurement_sigma_m > 0, "measurement_sigma_m", "be > 0", measurement_sigma_m)
      .require(height_weight >= 0, "height_weight", "be >= 0", height_weight)
      .require(max_misses >= 0, "max_misses", "be >= 0", max_misses)
      .require(pose_smoothing >= 0, "pose_smoothing", "be >= 0", pose_smoothing)
      .require(pose_order == 2 || pose_order == 3, "pose_order", "be 2 or 3", pose_order)
      .require(path_smoothing >= 0, "path_smoothing", "be >= 0", path_smoothing)
      .require(walking_speed >= 0, "walking_speed", "be >= 0", walking_speed)
      .require(fit_joint_weight >= 0, "fit_joint_weight", "be >= 0", fit_joint_weight)
      .problem();
}

const JsonFields<TrackOptions>& trackOptionsFields() {
  using T = TrackOptions;
  static const JsonFields<T> fields = JsonFields<T>()
                                          .add("enabled", &T::enabled)
                                          .add("frame_time_s", &T::frame_time_s)
                                          .add("gate_m", &T::gate_m)
                                          .add("acceleration_sigma", &T::acceleration_sigma)
                                          .add("measurement_sigma_m", &T::measurement_sigma_m)
                                          .add("height_weight", &T::height_weight)
                                          .add("max_misses", &T::max_misses)
                                          .add("shape", &T::shape)
                                          .add("temporal", &T::temporal)
                                          .add("pose_smoothing", &T::pose_smoothing)
                                          .add("pose_order", &T::pose_order)
                                          .add("path_smoothing", &T::path_smoothing)
                                          .add("walking_speed", &T::walking_speed)
                                          .add("fit_joint_weight", &T::fit_joint_weight);
  return fields;
}

nlohmann::json toJson(const TrackOptions& options) {
  nlohmann::json j;
  trackOptionsFields().write(options, j);
  return j;
}

TrackOptions trackOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(trackOptionsFields(), json, what);
}

std::string sequenceOf(const std::string& frame_id) {
  const std::size_t slash = frame_id.rfind('/');
  return slash == std::string::npos ? std::string() : frame_id.substr(0, slash);
}

// The Hungarian method in its shortest-augmenting-path form with potentials (Kuhn-Munkres,
// O(n^2 m) for n rows <= m columns); written here because Debian packages no C++ assignment
// solver lighter than a whole optimisation suite.
std::vector<int> hungarianAssignment(const Eigen::MatrixXd& cost) {
  const Eigen::Index rows = cost.rows(), cols = cost.cols();
  std::vector<int> out(static_cast<std::size_t>(rows), -1);
  if (rows == 0 || cols == 0) return out;
  if (rows > cols) {  // solve the transpose, then invert the answer
    const std::vector<int> t = hungarianAssignment(cost.transpose());
    for (std::size_t c = 0; c < t.size(); ++c)
      if (t[c] >= 0) out[static_cast<std::size_t>(t[c])] = static_cast<int>(c);
    return out;
  }
  // Forbidden pairs cost more than any sum of allowed ones, so they are taken only when a row
  // has nothing else; such answers are dropped below.
  double allowed_sum = 0;
  for (Eigen::Index i = 0; i < rows; ++i)
    for (Eigen::Index j = 0; j < cols; ++j)
      if (cost(i, j) < kNoAssignment) allowed_sum += std::abs(cost(i, j));
  const double forbidden = 10 * (allowed_sum + 1);
  const auto a = [&](Eigen::Index i, Eigen::Index j) {
    return cost(i - 1, j - 1) < kNoAssignment ? cost(i - 1, j - 1) : forbidden;
  };
  const double inf = std::numeric_limits<double>::infinity();
  const auto n = static_cast<std::size_t>(rows), m = static_cast<std::size_t>(cols);
  std::vector<double> u(n + 1, 0), v(m + 1, 0);
  std::vector<std::size_t> p(m + 1, 0), way(m + 1, 0);
  for (std::size_t i = 1; i <= n; ++i) {
    p[0] = i;
    std::size_t j0 = 0;
    std::vector<double> minv(m + 1, inf);
    std::vector<char> used(m + 1, 0);
    do {
      used[j0] = 1;
      const std::size_t i0 = p[j0];
      double delta = inf;
      std::size_t j1 = 0;
      for (std::size_t j = 1; j <= m; ++j) {
        if (used[j]) continue;
        const double cur =
            a(static_cast<Eigen::Index>(i0), static_cast<Eigen::Index>(j)) - u[i0] - v[j];
        if (cur < minv[j]) {
          minv[j] = cur;
          way[j] = j0;
        }
        if (minv[j] < delta) {
          delta = minv[j];
          j1 = j;
        }
      }
      for (std::size_t j = 0; j <= m; ++j) {
        if (used[j]) {
          u[p[j]] += delta;
          v[j] -= delta;
        } else {
          minv[j] -= delta;
        }
      }
      j0 = j1;
    } while (p[j0] != 0);
    do {
      const std::size_t j1 = way[j0];
      p[j0] = p[j1];
      j0 = j1;
    } while (j0 != 0);
  }
  for (std::size_t j = 1; j <= m; ++j) {
    if (p[j] == 0) continue;
    const Eigen::Index i = static_cast<Eigen::Index>(p[j]) - 1,
                       c = static_cast<Eigen::Index>(j) - 1;
    if (cost(i, c) < kNoAssignment) out[static_cast<std::size_t>(i)] = static_cast<int>(c);
  }
  return out;
}

namespace {

// Constant-velocity Kalman filter on (x, y, vx, vy).
struct Kalman {
  Eigen::Vector4d x = Eigen::Vector4d::Zero();
  Eigen::Matrix4d p = Eigen::Matrix4d::Identity();

  void predict(double dt, double accel_sigma) {
    Eigen::Matrix4d f = Eigen::Matrix4d::Identity();
    f(0, 2) = f(1, 3) = dt;
    const double q = accel_sigma * accel_sigma;
    Eigen::Matrix4d qm = Eigen::Matrix4d::Zero();
    for (int a = 0; a < 2; ++a) {
      qm(a, a) = q * dt * dt * dt * dt / 4;
      qm(a, a + 2) = qm(a + 2, a) = q * dt * dt * dt / 2;
      qm(a + 2, a + 2) = q * dt * dt;
    }
    x = f * x;
    p = f * p * f.transpose() + qm;
  }
  // The prediction's position uncertainty (metres, the larger axis).
  double sigma(double measurement_sigma) const {
    return std::sqrt(std::max(p(0, 0), p(1, 1)) + measurement_sigma * measurement_sigma);
  }
  void update(const Eigen::Vector2d& z, double measurement_sigma) {
    Eigen::Matrix<double, 2, 4> h = Eigen::Matrix<double, 2, 4>::Zero();
    h(0, 0) = h(1, 1) = 1;
    const Eigen::Matrix2d s =
        h * p * h.transpose() + measurement_sigma * measurement_sigma * Eigen::Matrix2d::Identity();
    const Eigen::Matrix<double, 4, 2> k = p * h.transpose() * s.inverse();
    x += k * (z - h * x);
    p = (Eigen::Matrix4d::Identity() - k * h) * p;
  }
};

struct LiveTrack {
  std::size_t index = 0;  // into the output
  Kalman kf;
  double height = 0;
  int unseen = 0;  // frames in a row without a person
};

double boxHeight(const Box3& b) {
  return b.size.z();
}

}  // namespace

std::vector<Track> linkTracks(std::vector<FrameResult>& frames, const TrackOptions& options) {
  requireValid(options.Check(), "track options");
  std::vector<Track> tracks;
  std::vector<LiveTrack> live;
  const double dt = options.frame_time_s, ms = options.measurement_sigma_m;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    std::vector<PersonResult>& persons = frames[f].persons;
    for (PersonResult& p : persons) p.track_id = -1;
    for (LiveTrack& t : live) t.kf.predict(dt, options.acceleration_sigma);
    std::vector<std::size_t> cand;  // reconstructed persons of this frame
    for (std::size_t k = 0; k < persons.size(); ++k)
      if (persons[k].reconstructed) cand.push_back(k);
    Eigen::MatrixXd cost =
        Eigen::MatrixXd::Constant(static_cast<Eigen::Index>(live.size()),
                                  static_cast<Eigen::Index>(cand.size()), kNoAssignment);
    for (std::size_t t = 0; t < live.size(); ++t) {
      const double gate = options.gate_m + 2 * live[t].kf.sigma(ms);
      for (std::size_t c = 0; c < cand.size(); ++c) {
        const Box3& b = persons[cand[c]].box;
        const double d = (b.center.head<2>() - live[t].kf.x.head<2>()).norm();
        if (d <= gate)
          cost(static_cast<Eigen::Index>(t), static_cast<Eigen::Index>(c)) =
              d + options.height_weight * std::abs(boxHeight(b) - live[t].height);
      }
    }
    const std::vector<int> assigned = hungarianAssignment(cost);
    std::vector<char> taken(cand.size(), 0), candidate_taken(frames[f].candidates.size(), 0);
    for (std::size_t t = 0; t < live.size(); ++t) {
      LiveTrack& lt = live[t];
      if (assigned[t] >= 0) {
        const std::size_t k = cand[static_cast<std::size_t>(assigned[t])];
        taken[static_cast<std::size_t>(assigned[t])] = 1;
        PersonResult& p = persons[k];
        lt.kf.update(p.box.center.head<2>(), ms);
        lt.height += 0.3 * (boxHeight(p.box) - lt.height);
        lt.unseen = 0;
        Track& tr = tracks[lt.index];
        tr.misses += static_cast<int>(f - tr.frames.back()) - 1;
        tr.frames.push_back(f);
        tr.persons.push_back(k);
        p.track_id = tr.id;
        continue;
      }
      // No person: a sparse candidate near the prediction keeps the track on its person.
      int best = -1;
      double best_d = options.gate_m;
      for (std::size_t c = 0; c < frames[f].candidates.size(); ++c) {
        const double d = (frames[f].candidates[c].box.center.head<2>() - lt.kf.x.head<2>()).norm();
        if (!candidate_taken[c] && d < best_d) {
          best_d = d;
          best = static_cast<int>(c);
        }
      }
      if (best >= 0) {
        candidate_taken[static_cast<std::size_t>(best)] = 1;
        lt.kf.update(frames[f].candidates[static_cast<std::size_t>(best)].box.center.head<2>(),
                     2 * ms);
      }
      ++lt.unseen;
    }
    std::erase_if(live, [&](const LiveTrack& t) { return t.unseen > options.max_misses; });
    for (std::size_t c = 0; c < cand.size(); ++c) {
      if (taken[c]) continue;
      PersonResult& p = persons[cand[c]];
      Track tr;
      tr.id = static_cast<int>(tracks.size()) + 1;
      tr.frames.push_back(f);
      tr.persons.push_back(cand[c]);
      p.track_id = tr.id;
      LiveTrack lt;
      lt.index = tracks.size();
      lt.kf.x << p.box.center.x(), p.box.center.y(), 0, 0;
      lt.kf.p = Eigen::Vector4d(ms * ms, ms * ms, 1.5 * 1.5, 1.5 * 1.5).asDiagonal();
      lt.height = boxHeight(p.box);
      tracks.push_back(std::move(tr));
      live.push_back(lt);
    }
  }
  for (Track& t : tracks) {
    for (std::size_t o = 0; o < t.frames.size(); ++o) {
      const PersonResult& p = frames[t.frames[o]].persons[t.persons[o]];
      t.mean_points += p.num_points;
      t.mean_score += p.person_score;
    }
    t.mean_points /= static_cast<double>(t.frames.size());
    t.mean_score /= static_cast<double>(t.frames.size());
  }
  return tracks;
}

namespace {

// How much an observation counts in the track's shape and smoothing: its points (saturating at
// 100) times its person score.
double evidence(const PersonResult& p) {
  return std::max(0.02, std::min(1.0, p.num_points / 100.0) * std::max(0.05, p.person_score));
}

// How much a body counts against the pose smoothing: its points (up to 1,000) times its score,
// not normalised per track, so that near people, whose bodies the network gets right frame by
// frame (fast limbs included), are smoothed less than far ones seen by a few dozen points.
double poseEvidence(const PersonResult& p) {
  return std::clamp(p.num_points / 100.0, 0.05, 10.0) * std::max(0.05, p.person_score);
}

void setBody(PersonResult& p, const BodyModel& model, const BodyParams& params) {
  if (!p.frame_params) p.frame_params = p.params;
  p.params = params;
  const BodyOutput out = model.forward(params);
  p.joints = out.joints;
  p.vertices = out.vertices;
}

double weightedMedian(std::vector<std::pair<double, double>> v) {  // (value, weight)
  std::sort(v.begin(), v.end());
  double total = 0;
  for (const auto& [x, w] : v) total += w;
  double acc = 0;
  for (const auto& [x, w] : v) {
    acc += w;
    if (acc >= 0.5 * total) return x;
  }
  return v.back().first;
}

}  // namespace

void applyTrackShape(std::vector<FrameResult>& frames, std::vector<Track>& tracks,
                     const BodyModel& model) {
  for (Track& t : tracks) {
    const Eigen::Index nb = frames[t.frames[0]].persons[t.persons[0]].params.betas.size();
    t.betas = Eigen::VectorXd::Zero(nb);
    for (Eigen::Index c = 0; c < nb; ++c) {
      std::vector<std::pair<double, double>> v;
      for (std::size_t o = 0; o < t.frames.size(); ++o) {
        const PersonResult& p = frames[t.frames[o]].persons[t.persons[o]];
        v.emplace_back(p.params.betas(c), evidence(p));
      }
      t.betas(c) = weightedMedian(std::move(v));
    }
    double spread = 0;
    for (std::size_t o = 0; o < t.frames.size(); ++o) {
      PersonResult& p = frames[t.frames[o]].persons[t.persons[o]];
      spread += (p.params.betas - t.betas).squaredNorm();
      if (t.frames.size() > 1) {
        BodyParams q = p.params;
        q.betas = t.betas;
        setBody(p, model, q);
      }
    }
    t.betas_spread = std::sqrt(spread / static_cast<double>(t.frames.size()));
  }
}

namespace {

// Solves, for every column of `y` (T x C), min sum_t w_t (x_t - y_t)^2 + la |D x|^2, D the
// difference of `order` (2: acceleration, 3: jerk): a banded system, one factorisation for all
// columns.
Eigen::MatrixXd smoothColumns(const Eigen::MatrixXd& y, const Eigen::VectorXd& w, double la,
                              int order) {
  const Eigen::Index n = y.rows();
  std::vector<double> c = {1};  // the difference's stencil: binomial, alternating signs
  for (int k = 0; k < order; ++k) {
    std::vector<double> next(c.size() + 1, 0);
    for (std::size_t i = 0; i < c.size(); ++i) {
      next[i] += c[i];
      next[i + 1] -= c[i];
    }
    c = std::move(next);
  }
  const auto width = static_cast<Eigen::Index>(c.size());
  std::vector<Eigen::Triplet<double>> tr;
  for (Eigen::Index t = 0; t < n; ++t) tr.emplace_back(t, t, w(t) + 1e-9);
  for (Eigen::Index t = 0; t + width <= n; ++t) {  // la (sum_a c_a x_{t+a})^2
    for (Eigen::Index a = 0; a < width; ++a)
      for (Eigen::Index b = 0; b < width; ++b)
        tr.emplace_back(t + a, t + b,
                        la * c[static_cast<std::size_t>(a)] * c[static_cast<std::size_t>(b)]);
  }
  Eigen::SparseMatrix<double> a(n, n);
  a.setFromTriplets(tr.begin(), tr.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(a);
  return solver.solve(w.asDiagonal() * y);
}

// smoothColumns iteratively reweighted: each row's weight `w0` times the Cauchy weight at
// `scale` of its residual (`residual(data row, smoothed row)`), three rounds; then rows more
// than 3 scales off are dropped (weight 0: they take their neighbours' smoothed values whole,
// not a blend with their own) for a last solve. Rows of weight 0 (no data) stay 0.
template <class Residual>
Eigen::MatrixXd robustSmooth(const Eigen::MatrixXd& y, const Eigen::VectorXd& w0, double la,
                             int order, double scale, const Residual& residual) {
  constexpr double kDropped = 3;  // scales
  Eigen::VectorXd w = w0;
  Eigen::MatrixXd x = smoothColumns(y, w, la, order);
  for (int it = 0; it < 4; ++it) {
    for (Eigen::Index r = 0; r < y.rows(); ++r) {
      const double e = residual(y.row(r).transpose(), x.row(r).transpose()) / scale;
      w(r) = it < 3 ? w0(r) / (1 + e * e) : (e > kDropped ? 0.0 : w(r));
    }
    x = smoothColumns(y, w, la, order);
  }
  return x;
}

}  // namespace

void refineTemporal(std::vector<FrameResult>& frames, const std::vector<Track>& tracks,
                    const BodyModel& model, const TrackOptions& options, const TrackPoints* points,
                    const Control& control) {
  constexpr double kJointScale = 0.08, kTranslScale = 0.15;  // Cauchy scales, m
  // MeshIK on the smoothed meshes; a copy of the model, made once.
  // With one shape per track (options.shape) the betas stay the track's.
  std::optional<MeshIk> ik;
  MeshIkOptions ik_options;
  if (options.shape) ik_options.shape_rounds = 0;
  if (options.pose_smoothing > 0) ik.emplace(model, ik_options);
  for (const Track& t : tracks) {
    if (t.frames.size() < 3) continue;
    // One row per frame from the first to the last; missed frames have no data (weight 0).
    const std::size_t first = t.frames.front();
    const auto rows = static_cast<Eigen::Index>(t.frames.back() - first + 1);
    Eigen::VectorXd evid = Eigen::VectorXd::Zero(rows), pose_evid = evid;
    std::vector<const BodyParams*> obs(static_cast<std::size_t>(rows), nullptr);
    for (std::size_t o = 0; o < t.frames.size(); ++o) {
      const PersonResult& p = frames[t.frames[o]].persons[t.persons[o]];
      const auto r = static_cast<Eigen::Index>(t.frames[o] - first);
      obs[static_cast<std::size_t>(r)] = &p.params;
      evid(r) = evidence(p);
      pose_evid(r) = poseEvidence(p);
    }
    evid /= evid.sum() / static_cast<double>(t.frames.size());  // mean 1 over the observations
    // The path on the ground first, smoothed: where the person walks tells which way they face.
    // (Only for that: the bodies keep their own translations until the pose smoothing, which
    // does not flatten the sway and bob of a walker's or runner's steps as this would.)
    Eigen::MatrixXd ty = Eigen::MatrixXd::Zero(rows, 2);
    for (Eigen::Index r = 0; r < rows; ++r)
      if (const BodyParams* b = obs[static_cast<std::size_t>(r)])
        ty.row(r) = b->transl.head<2>().transpose();
    const Eigen::MatrixXd tx = robustSmooth(
        ty, evid, options.path_smoothing, 2, kTranslScale,
        [](const Eigen::VectorXd& a, const Eigen::VectorXd& b) { return (a - b).norm(); });
    // Root rotations; a body that faces against its walking direction (faster than
    // options.walking_speed) is turned about the vertical through its pelvis: people walk
    // forwards, and a front/back flip is the network's commonest large error.
    std::vector<Eigen::Matrix3d> root(static_cast<std::size_t>(rows), Eigen::Matrix3d::Identity());
    for (Eigen::Index r = 0; r < rows; ++r) {
      const BodyParams* b = obs[static_cast<std::size_t>(r)];
      if (b == nullptr) continue;
      Eigen::Matrix3d& rr = root[static_cast<std::size_t>(r)];
      rr = axisAngleToMatrix(b->pose.row(0).transpose());
      const Eigen::Index a = std::max<Eigen::Index>(0, r - 2), c = std::min(rows - 1, r + 2);
      if (c == a) continue;
      const Eigen::Vector2d velocity =
          (tx.row(c) - tx.row(a)).transpose() / ((c - a) * options.frame_time_s);
      const Eigen::Vector2d facing = (rr * Eigen::Vector3d::UnitZ()).head<2>();  // model z: forward
      if (options.walking_speed > 0 && velocity.norm() > options.walking_speed &&
          facing.dot(velocity) < 0)
        rr = Eigen::AngleAxisd(std::numbers::pi, Eigen::Vector3d::UnitZ()) * rr;
    }
    // The observed bodies: the turned roots.
    std::vector<BodyParams> seen(static_cast<std::size_t>(rows));
    for (Eigen::Index r = 0; r < rows; ++r) {
      const BodyParams* b = obs[static_cast<std::size_t>(r)];
      if (b == nullptr) continue;
      BodyParams& q = seen[static_cast<std::size_t>(r)];
      q = *b;
      q.pose.row(0) = matrixToAxisAngle(root[static_cast<std::size_t>(r)]).transpose();
    }
    if (!ik) {  // no pose smoothing: the turn-round only
      for (std::size_t o = 0; o < t.frames.size(); ++o)
        setBody(frames[t.frames[o]].persons[t.persons[o]], model, seen[t.frames[o] - first]);
      continue;
    }
    // One row per frame: the joints, then the vertices (world positions: the jerk penalty leaves
    // a steady walk alone).
    const Eigen::Index nv = model.numVertices(), nj = 3 * kNumJoints;
    Eigen::MatrixXd y = Eigen::MatrixXd::Zero(rows, nj + 3 * nv);
    for (Eigen::Index r = 0; r < rows; ++r) {
      if (obs[static_cast<std::size_t>(r)] == nullptr) continue;
      const BodyOutput out = model.forward(seen[static_cast<std::size_t>(r)]);
      y.row(r).head(nj) = Eigen::Map<const Eigen::RowVectorXd>(out.joints.data(), nj);
      y.row(r).tail(3 * nv) = Eigen::Map<const Eigen::RowVectorXd>(out.vertices.data(), 3 * nv);
    }
    const Eigen::MatrixXd x =
        robustSmooth(y, pose_evid, options.pose_smoothing, options.pose_order, kJointScale,
                     [n = nj](const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
                       return std::sqrt((a.head(n) - b.head(n)).squaredNorm() / kNumJoints);
                     });
    // Each frame's body from its smoothed mesh and joints (MeshIK, the engine's own solver),
    // its shape started from the frame's betas.
    for (std::size_t o = 0; o < t.frames.size(); ++o) {
      const std::size_t r = t.frames[o] - first;
      const auto ri = static_cast<Eigen::Index>(r);
      const Points3 mesh = Eigen::Map<const Points3>(x.row(ri).tail(3 * nv).eval().data(), nv, 3);
      KeypointSet joints;
      joints.positions = Eigen::Map<const JointPositions>(x.row(ri).head(nj).eval().data());
      joints.weight.fill(1.0);
      const MeshIkResult solved = ik->solve(mesh, &seen[r].betas, &joints);
      setBody(frames[t.frames[o]].persons[t.persons[o]], model, solved.params);
    }
  }
  if (points == nullptr || options.fit_joint_weight <= 0) return;
  // Each refined body fitted to its points, from itself, its joints as keypoints.
  std::vector<std::pair<std::size_t, std::size_t>> jobs;  // (frame, person)
  for (const Track& t : tracks) {
    if (t.frames.size() < 3) continue;
    for (std::size_t o = 0; o < t.frames.size(); ++o) {
      const std::size_t f = t.frames[o], p = t.persons[o];
      if (f < points->points.size() && p < points->points[f].size() &&
          !points->points[f][p].empty())
        jobs.emplace_back(f, p);
    }
  }
  std::size_t done = 0;
  std::mutex reporting;  // the progress callback is not bound to be thread-safe
  control.pool().parallelFor(jobs.size(), [&](std::size_t i) {
    if (control.cancelled()) return;
    const auto [f, p] = jobs[i];
    PersonResult& person = frames[f].persons[p];
    KeypointSet keypoints;
    keypoints.positions = person.joints;
    keypoints.weight.fill(options.fit_joint_weight);
    // One shape per track: the fit keeps the track's betas (within 1e-3, as a locked shape).
    FitAnchor keep_shape;
    keep_shape.reference = person.params;
    keep_shape.shape_weight = 1e3;
    const FitResult fitted =
        fitBody(model, points->prior, keypoints, points->points[f][p], points->fit, &person.params,
                control.quiet(), options.shape ? &keep_shape : nullptr);
    if (fitted.summary.termination == Termination::kCancelled) return;
    person.params = fitted.params;  // frame_params, the engine's body, was kept by setBody
    person.joints = fitted.body.joints;
    person.vertices = fitted.body.vertices;
    const std::lock_guard lock(reporting);
    control.report(Progress{++done, jobs.size(), "fits"});
  });
}

std::vector<Track> trackSequence(std::vector<FrameResult>& frames, const BodyModel& model,
                                 const TrackOptions& options) {
  for (FrameResult& f : frames) {
    for (PersonResult& p : f.persons) {
      if (!p.frame_params) continue;
      p.params = *p.frame_params;
      p.frame_params.reset();
      const BodyOutput out = model.forward(p.params);
      p.joints = out.joints;
      p.vertices = out.vertices;
    }
  }
  std::vector<Track> tracks = linkTracks(frames, options);
  if (options.shape) applyTrackShape(frames, tracks, model);
  if (options.temporal) refineTemporal(frames, tracks, model, options);
  return tracks;
}

double TrackEvaluation::mota() const {
  return truth > 0 ? 1.0 - static_cast<double>(misses + false_positives + id_switches) / truth
                   : 0.0;
}

double TrackEvaluation::idf1() const {
  const int idfp = predictions - idtp, idfn = truth - idtp;
  return idtp > 0 ? 2.0 * idtp / (2.0 * idtp + idfp + idfn) : 0.0;
}

TrackEvaluation evaluateTracks(const std::vector<FrameResult>& frames,
                               const std::vector<std::vector<PersonAnnotation>>& truth,
                               const BodyModel& model, const TrackEvalOptions& options) {
  if (frames.size() != truth.size())
    throw InputError(fmt::format("evaluateTracks: {} frames but {} annotation lists", frames.size(),
                                 truth.size()));
  TrackEvaluation e;
  e.frames = static_cast<int>(frames.size());
  std::map<int, int> last_track;                // true id -> track it was last matched to
  std::map<int, bool> tracked_before;           // true id -> matched in its previous counted frame
  std::map<std::pair<int, int>, int> together;  // (true id, track id) -> person-frames
  std::set<int> truth_ids, track_ids;
  // Per true id: the last frames' joints (true, predicted) while matched to one track.
  struct Recent {
    int track = -1;
    std::size_t frame = 0;
    std::vector<std::pair<JointPositions, JointPositions>> joints;
  };
  std::map<int, Recent> recent;
  for (std::size_t f = 0; f < frames.size(); ++f) {
    const FrameResult& r = frames[f];
    // CLEAR-MOT: a true person stays with the track it was matched to in the previous frame
    // while that track's person is still within reach; the others are matched afresh (closest
    // pairs first). Without this, two people side by side would trade matches (and count
    // identity switches) whenever their distances tie.
    const TruthMatch m =
        matchToTruth(r, truth[f], model, options.match_m, [&](std::size_t t, std::size_t p) {
          const auto last = last_track.find(truth[f][t].id);
          return last != last_track.end() && r.persons[p].track_id == last->second;
        });
    std::vector<char> ignored(r.persons.size(), 0);
    for (std::size_t t = 0; t < truth[f].size(); ++t) {
      const PersonAnnotation& a = truth[f][t];
      const bool counts = (a.num_points < 0 || a.num_points >= options.min_points) &&
                          m.truth_at[t].head<2>().norm() <= options.max_distance_m;
      const int p = m.truth_person[t];
      if (!counts) {  // a person too sparse or far to count: whatever matches it is no error
        if (p >= 0) ignored[static_cast<std::size_t>(p)] = 1;
        continue;
      }
      ++e.truth;
      truth_ids.insert(a.id);
      if (p < 0) {
        ++e.misses;
        if (tracked_before.count(a.id) != 0) tracked_before[a.id] = false;
        continue;
      }
      const PersonResult& pr = r.persons[static_cast<std::size_t>(p)];
      ++e.matches;
      const auto last = last_track.find(a.id);
      if (last != last_track.end() && last->second != pr.track_id) ++e.id_switches;
      const auto before = tracked_before.find(a.id);
      if (before != tracked_before.end() && !before->second) ++e.fragmentations;
      last_track[a.id] = pr.track_id;
      tracked_before[a.id] = true;
      ++together[{a.id, pr.track_id}];
      if (!pr.reconstructed || !a.params) continue;
      const BodyOutput& gt = m.truth_bodies[t];
      const Points3 verts =
          pr.vertices.rows() > 0 ? pr.vertices : model.forward(pr.params).vertices;
      const double n = ++e.bodies;
      e.mpjpe_m += (mpjpe(pr.joints, gt.joints) - e.mpjpe_m) / n;
      e.pa_mpjpe_m += (paMpjpe(pr.joints, gt.joints) - e.pa_mpjpe_m) / n;
      e.mpvpe_m += (mpvpe(verts, gt.vertices) - e.mpvpe_m) / n;
      e.mpere += (hmr::mpere(verts, gt.vertices, model.data().faces).value - e.mpere) / n;
      Recent& rc = recent[a.id];
      if (rc.track != pr.track_id || rc.frame + 1 != f) rc.joints.clear();
      rc.track = pr.track_id;
      rc.frame = f;
      rc.joints.emplace_back(gt.joints, pr.joints);
      if (rc.joints.size() > 3) rc.joints.erase(rc.joints.begin());
      if (rc.joints.size() == 3) {
        const auto accel = [&](int which) {
          const auto& j = rc.joints;
          return which == 0 ? Points3(j[0].first - 2 * j[1].first + j[2].first)
                            : Points3(j[0].second - 2 * j[1].second + j[2].second);
        };
        const double err = 1000 * (accel(1) - accel(0)).rowwise().norm().mean();
        const double k = ++e.accel_samples;
        e.accel_error_mm += (err - e.accel_error_mm) / k;
        e.true_accel_mm += (1000 * accel(0).rowwise().norm().mean() - e.true_accel_mm) / k;
      }
    }
    for (std::size_t p = 0; p < r.persons.size(); ++p) {
      if (ignored[p]) continue;
      ++e.predictions;
      if (r.persons[p].track_id >= 0) track_ids.insert(r.persons[p].track_id);
      if (m.person_truth[p] < 0) ++e.false_positives;
    }
  }
  e.truth_tracks = static_cast<int>(truth_ids.size());
  e.predicted_tracks = static_cast<int>(track_ids.size());
  // IDF1's one-to-one assignment of true persons to tracks, maximising shared person-frames.
  const std::vector<int> ti(truth_ids.begin(), truth_ids.end()),
      pi(track_ids.begin(), track_ids.end());
  Eigen::MatrixXd cost = Eigen::MatrixXd::Constant(
      static_cast<Eigen::Index>(ti.size()), static_cast<Eigen::Index>(pi.size()), kNoAssignment);
  for (const auto& [key, n] : together) {
    const auto a = std::find(ti.begin(), ti.end(), key.first) - ti.begin();
    const auto b = std::find(pi.begin(), pi.end(), key.second) - pi.begin();
    if (b < static_cast<long>(pi.size())) cost(a, b) = -n;
  }
  const std::vector<int> best = hungarianAssignment(cost);
  for (std::size_t a = 0; a < best.size(); ++a)
    if (best[a] >= 0) e.idtp += static_cast<int>(-cost(static_cast<Eigen::Index>(a), best[a]));
  return e;
}

void mergeTrackEvaluation(TrackEvaluation& into, const TrackEvaluation& part) {
  const auto mix = [](double a, int na, double b, int nb) {
    return na + nb > 0 ? (a * na + b * nb) / (na + nb) : 0.0;
  };
  into.mpjpe_m = mix(into.mpjpe_m, into.bodies, part.mpjpe_m, part.bodies);
  into.pa_mpjpe_m = mix(into.pa_mpjpe_m, into.bodies, part.pa_mpjpe_m, part.bodies);
  into.mpvpe_m = mix(into.mpvpe_m, into.bodies, part.mpvpe_m, part.bodies);
  into.mpere = mix(into.mpere, into.bodies, part.mpere, part.bodies);
  into.accel_error_mm =
      mix(into.accel_error_mm, into.accel_samples, part.accel_error_mm, part.accel_samples);
  into.true_accel_mm =
      mix(into.true_accel_mm, into.accel_samples, part.true_accel_mm, part.accel_samples);
  into.frames += part.frames;
  into.truth += part.truth;
  into.predictions += part.predictions;
  into.matches += part.matches;
  into.misses += part.misses;
  into.false_positives += part.false_positives;
  into.id_switches += part.id_switches;
  into.fragmentations += part.fragmentations;
  into.truth_tracks += part.truth_tracks;
  into.predicted_tracks += part.predicted_tracks;
  into.idtp += part.idtp;
  into.bodies += part.bodies;
  into.accel_samples += part.accel_samples;
}

nlohmann::json toJson(const TrackEvaluation& e) {
  return {{"frames", e.frames},
          {"truth_person_frames", e.truth},
          {"predicted_person_frames", e.predictions},
          {"matches", e.matches},
          {"misses", e.misses},
          {"false_positives", e.false_positives},
          {"id_switches", e.id_switches},
          {"id_switches_per_100", e.truth > 0 ? 100.0 * e.id_switches / e.truth : 0.0},
          {"fragmentations", e.fragmentations},
          {"truth_tracks", e.truth_tracks},
          {"predicted_tracks", e.predicted_tracks},
          {"mota", e.mota()},
          {"idf1", e.idf1()},
          {"bodies", e.bodies},
          {"mpjpe_m", e.mpjpe_m},
          {"pa_mpjpe_m", e.pa_mpjpe_m},
          {"mpvpe_m", e.mpvpe_m},
          {"mpere", e.mpere},
          {"accel_samples", e.accel_samples},
          {"accel_error_mm_per_frame2", e.accel_error_mm},
          {"true_accel_mm_per_frame2", e.true_accel_mm}};
}

nlohmann::json tracksToJson(const std::vector<SequenceTracks>& sequences) {
  nlohmann::json seqs = nlohmann::json::array();
  for (const SequenceTracks& s : sequences) {
    nlohmann::json tracks = nlohmann::json::array();
    for (std::size_t k = 0; k < s.tracks.size(); ++k) {
      const Track& t = s.tracks[k];
      std::vector<std::string> ids;
      for (const std::size_t f : t.frames) ids.push_back(s.frame_ids[f]);
      tracks.push_back(
          {{"track_id", t.id},
           {"frames", ids},
           {"persons", k < s.person_ids.size() ? s.person_ids[k] : std::vector<int>{}},
           {"first", ids.front()},
           {"last", ids.back()},
           {"length", t.frames.size()},
           {"misses", t.misses},
           {"mean_points", t.mean_points},
           {"mean_score", t.mean_score},
           {"betas", std::vector<double>(t.betas.data(), t.betas.data() + t.betas.size())},
           {"betas_spread", t.betas_spread}});
    }
    seqs.push_back({{"sequence", s.sequence}, {"frames", s.frame_ids}, {"tracks", tracks}});
  }
  return {{"format", "hmr-tracks"}, {"version", 1}, {"sequences", seqs}};
}

}  // namespace hmr
