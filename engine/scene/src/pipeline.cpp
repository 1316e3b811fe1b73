#include "hmr/scene/pipeline.h"

#include <fmt/format.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <nlohmann/json.hpp>

#include "hmr/body/keypoints.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"
#include "hmr/scene/verify.h"
#include "hmr/solve/near_points.h"

namespace hmr {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

// The annotation that belongs to a found person: its box holds the person's centre, or its
// keypoints' centre lies within 0.7 m of it.
int matchAnnotation(const Frame& frame, const PersonCandidate& c) {
  int best = -1;
  double best_d = 0.7;
  for (std::size_t k = 0; k < frame.persons.size(); ++k) {
    const PersonAnnotation& a = frame.persons[k];
    Eigen::Vector3d at;
    if (a.box) {
      if (a.box->contains(c.box.center, 0.3)) return static_cast<int>(k);
      at = a.box->center;
    } else if (a.keypoints.count() > 0) {
      at.setZero();
      for (int j = 0; j < kNumJoints; ++j) {
        if (a.keypoints.weight[static_cast<std::size_t>(j)] > 0)
          at += a.keypoints.positions.row(j).transpose();
      }
      at /= a.keypoints.count();
    } else {
      continue;
    }
    const double d = (at - c.box.center).head<2>().norm();
    if (d < best_d) {
      best_d = d;
      best = static_cast<int>(k);
    }
  }
  return best;
}

// Seed of a crop's resampling, from its content: the same crop gives the same body wherever
// it is reconstructed (hmr run, the studio).
std::uint64_t cropSeed(const PointCloud& crop) {
  std::uint64_t h = mixSeed(crop.size(), 11);
  const std::size_t step = std::max<std::size_t>(1, crop.size() / 16);
  for (std::size_t i = 0; i < crop.size(); i += step) {
    for (int c = 0; c < 3; ++c) {
      std::uint32_t bits;
      std::memcpy(&bits, &crop.points[i][c], sizeof bits);
      h = mixSeed(h, bits);
    }
  }
  return h;
}

// Share of `points` within `radius` of a vertex of `vertices`, each point counted by its weight
// in `weights` (empty: all 1).
double explainedShare(const std::vector<Eigen::Vector3f>& points, const Points3& vertices,
                      double radius, const std::vector<float>& weights = {}) {
  const bool weighted = weights.size() == points.size();
  const std::vector<char> hit = nearVertices(points, vertices, radius);
  double near = 0, total = 0;
  for (std::size_t i = 0; i < points.size(); ++i) {
    const double w = weighted ? static_cast<double>(weights[i]) : 1.0;
    total += w;
    near += hit[i] ? w : 0;
  }
  return total > 0 ? near / total : 0;
}

}  // namespace

KeypointSet networkKeypoints(const NetworkBody& net, const KeypointSet& given, double weight) {
  KeypointSet k = given;
  JointPositions joints = net.joints;
  if (net.has_prn_joints) {
    for (std::size_t e = 0; e < kEvalJoints.size(); ++e)
      joints.row(kEvalJoints[e]) = net.prn_joints.row(static_cast<Eigen::Index>(e));
  }
  for (int j = 0; j < kNumJoints; ++j) {
    const auto uj = static_cast<std::size_t>(j);
    if (k.weight[uj] > 0) continue;
    k.positions.row(j) = joints.row(j);
    k.weight[uj] = weight;
  }
  return k;
}

FitResult fitFromNetwork(const BodyModel& model, const PosePrior* prior, const NetworkBody& net,
                         const KeypointSet& given, const std::vector<Eigen::Vector3f>& points,
                         const PipelineOptions& options, const Control& control) {
  const KeypointSet guided =
      networkKeypoints(net, given, options.fit.keypoint_sigma_m / options.network_joint_sigma_m);
  return fitBody(model, prior, guided, points, options.fit, &net.params, control);
}

const char* engineName(PersonEngine engine) {
  switch (engine) {
    case PersonEngine::kLidarHmr:
      return "lidar-hmr";
    case PersonEngine::kLidarHmrFit:
      return "lidar-hmr+fit";
    case PersonEngine::kSmplifyCloud:
      break;
  }
  return "smplify-cloud";
}

std::string PipelineOptions::Check() const {
  OptionCheck c;
  c.nested("localize", localize.Check())
      .require(finder != PersonFinder::kSeeds || !seeds.empty(), "seeds",
               "hold at least one point for finder 'seeds'", static_cast<double>(seeds.size()));
  for (std::size_t i = 0; i < seeds.size(); ++i) {
    c.require(seeds[i].allFinite(), fmt::format("seeds[{}]", i), "be finite",
              fmt::format("{}, {}, {}", seeds[i].x(), seeds[i].y(), seeds[i].z()));
  }
  return c.nested("fit", fit.Check())
      .require(heading_starts >= 1 && heading_starts <= 16, "heading_starts", "lie in [1, 16]",
               heading_starts)
      .require(engine_points >= 16 && engine_points <= 100000, "engine_points",
               "lie in [16, 100000]", engine_points)
      .require(min_points >= 0, "min_points", "be >= 0", min_points)
      .require(network_joint_sigma_m > 0 && network_joint_sigma_m < 10, "network_joint_sigma_m",
               "lie in (0, 10)", network_joint_sigma_m)
      .require(min_person_score >= 0 && min_person_score <= 1, "min_person_score", "lie in [0, 1]",
               min_person_score)
      .require(min_person_points >= 0, "min_person_points", "be >= 0", min_person_points)
      .problem();
}

const JsonFields<PipelineOptions>& pipelineOptionsFields() {
  using P = PipelineOptions;
  static const JsonFields<P> fields =
      JsonFields<P>()
          .addObject("localize", &P::localize, localizeOptionsFields())
          .addEnum("finder", &P::finder,
                   {{PersonFinder::kClusters, "clusters"},
                    {PersonFinder::kBoxes, "boxes"},
                    {PersonFinder::kSeeds, "seeds"}})
          .addCustom(
              "seeds",  // [[x, y, z], ...]
              [](const P& o, nlohmann::json& v) {
                v = nlohmann::json::array();
                for (const auto& s : o.seeds) v.push_back({s.x(), s.y(), s.z()});
              },
              [](const nlohmann::json& v, P& o, const std::string& what, const std::string& path) {
                const auto bad = [&] {
                  return InputError(
                      fmt::format("{}: key '{}' must be a list of [x, y, z] points", what, path));
                };
                if (!v.is_array()) throw bad();
                o.seeds.clear();
                for (const auto& p : v) {
                  if (!p.is_array() || p.size() != 3) throw bad();
                  Eigen::Vector3d s;
                  for (int k = 0; k < 3; ++k) {
                    if (!p[static_cast<std::size_t>(k)].is_number()) throw bad();
                    s[k] = p[static_cast<std::size_t>(k)].get<double>();
                  }
                  o.seeds.push_back(s);
                }
              })
          .addObject("fit", &P::fit, fitOptionsFields())
          .add("heading_starts", &P::heading_starts)
          .add("engine_points", &P::engine_points)
          .add("min_points", &P::min_points)
          .add("use_keypoints", &P::use_keypoints)
          .addEnum("engine", &P::engine,
                   {{PersonEngine::kSmplifyCloud, "smplify-cloud"},
                    {PersonEngine::kLidarHmr, "lidar-hmr"},
                    {PersonEngine::kLidarHmrFit, "lidar-hmr+fit"}})
          .add("network_joint_sigma_m", &P::network_joint_sigma_m)
          .add("min_person_score", &P::min_person_score)
          .add("min_person_points", &P::min_person_points);
  return fields;
}

nlohmann::json toJson(const PipelineOptions& options) {
  nlohmann::json j;
  pipelineOptionsFields().write(options, j);
  return j;
}

PipelineOptions pipelineOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(pipelineOptionsFields(), json, what);
}

double selfCheckMpere(const BodyModel& model, const BodyParams& params, const Points3& vertices) {
  BodyParams rest;
  rest.betas = params.betas;
  return mpere(vertices, model.forward(rest).vertices, model.data().faces).value;
}

double personScore(double verifier_score, double explained_share) {
  const double verified = verifier_score >= 0 ? verifier_score : 1.0;
  return verified * std::clamp((explained_share - 0.2) / 0.4, 0.0, 1.0);
}

PersonResult reconstructPerson(const BodyModel& model, const PosePrior* prior, const Crop& crop,
                               const PersonAnnotation* annotation, const BodyParams* init,
                               const PipelineOptions& options, const Control& control,
                               const BodyNetwork& network) {
  requireValid(options.Check(), "pipeline options");
  const bool learned = options.engine != PersonEngine::kSmplifyCloud && init == nullptr;
  if (learned && !network)
    throw InputError(fmt::format("engine {} needs the network's weights (hmr-net loads them)",
                                 engineName(options.engine)));
  const auto start = Clock::now();
  PersonResult r;
  r.box = crop.box;
  r.num_points = static_cast<int>(crop.cloud.size());
  r.distance = crop.distance;
  r.crop = crop.cloud;
  r.annotation_id = annotation != nullptr ? annotation->id : -1;
  KeypointSet keypoints;
  if (options.use_keypoints && annotation != nullptr) keypoints = annotation->keypoints;
  // Too few points for a body, unless keypoints place it (a far person whose joints a user set
  // in the studio, or a dataset's; 3 place and turn the body) for the fit: it needs no points.
  if (r.num_points < options.min_points && (learned || keypoints.count() < 3)) {
    r.engine = "none (too few points)";
    return r;
  }
  const std::vector<Eigen::Vector3f> points =
      resamplePoints(crop.cloud.points, static_cast<std::size_t>(options.engine_points),
                     cropSeed(crop.cloud), false);
  const Control inner = control.quiet();
  FitResult best;
  std::vector<float> point_weights;  // for the explained share (empty: every point counts 1)
  if (learned) {
    const NetworkBody net = network(crop.cloud);
    r.network_confidence = net.person_confidence;
    if (options.engine == PersonEngine::kLidarHmr) {
      point_weights = net.point_confidence;
      best.params = net.params;
      best.body.joints = net.joints;
      best.body.vertices = net.vertices;
      best.summary.termination = Termination::kConverged;
      best.summary.message = "network";
      best.summary.points_used = static_cast<int>(crop.cloud.size());
    } else {
      best = fitFromNetwork(model, prior, net, keypoints, points, options, inner);
    }
    r.engine = engineName(options.engine);
    if (options.engine == PersonEngine::kLidarHmrFit && keypoints.count() > 0)
      r.engine += "+keypoints";
  } else {
    best = init != nullptr ? fitBody(model, prior, keypoints, points, options.fit, init, inner)
                           : fitFromColdStart(model, prior, keypoints, points, options.fit,
                                              options.heading_starts, inner);
    r.engine = keypoints.count() > 0 ? "smplify-cloud+keypoints" : "smplify-cloud";
  }
  r.reconstructed = true;
  r.params = best.params;
  r.joints = best.body.joints;
  r.vertices = best.body.vertices;
  r.fit = best.summary;
  r.self_check_mpere = selfCheckMpere(model, best.params, best.body.vertices);
  // Points within this distance of the body count as explained: 5 cm for a body fitted to the
  // points, 15 cm for the network's own body (lidar-hmr), which is not fitted to them (about
  // 18 cm MPJPE on held-out scenes: at 5 cm it explained a median 28% of a true person's points).
  // The network's body counts each point by the network's own belief that it is the person's:
  // a neighbour's or an occluder's points in the crop do not count against it.
  const bool fitted = !learned || options.engine != PersonEngine::kLidarHmr;
  r.explained_share =
      explainedShare(crop.cloud.points, best.body.vertices, fitted ? 0.05 : 0.15, point_weights);
  r.person_score = personScore(-1, r.explained_share);
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

FrameResult processFrame(const Frame& frame, const BodyModel& model, const PosePrior* prior,
                         const PipelineOptions& options, const Control& control,
                         const BodyNetwork& network, const PersonVerifier* verifier) {
  requireValid(options.Check(), "pipeline options");
  FrameResult out;
  out.source = frame.source.string();
  out.reader = frame.reader;
  out.points = frame.cloud.size();
  out.dropped_non_finite = frame.dropped_non_finite;
  out.origin = frame.cloud.origin;
  const auto start = Clock::now();
  std::vector<Crop> crops;
  std::vector<int> annotations;         // per crop: index into frame.persons, or -1
  std::vector<double> verifier_scores;  // per crop (-1: not verified)
  if (frame.single_person) {
    out.finder = "segmented";
    Crop crop;
    crop.cloud = frame.cloud;
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
    for (const auto& p : frame.cloud.points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (!frame.cloud.empty()) {
      crop.centre = 0.5f * (lo + hi);
      crop.box.center = crop.centre.cast<double>();
      crop.box.size = (hi - lo).cast<double>();
      crop.distance = crop.box.center.head<2>().norm();
    }
    crops.push_back(std::move(crop));
    annotations.push_back(frame.persons.empty() ? -1 : 0);
    verifier_scores.push_back(-1);
  } else {
    Localization loc;
    std::vector<PersonCandidate> found;
    std::vector<int> given_annotation;
    if (options.finder == PersonFinder::kClusters) {
      out.finder = "clusters";
      loc = localizePersons(frame.cloud, options.localize);
      std::erase_if(loc.persons, [&](const PersonCandidate& c) {
        if (static_cast<int>(c.indices.size()) >= options.min_person_points) return false;
        out.candidates.push_back(
            {c.box, static_cast<int>(c.indices.size()), c.distance});  // too sparse to judge
        return true;
      });
      if (verifier != nullptr) {
        scoreCandidates(frame.cloud, *verifier, loc);
        std::erase_if(loc.persons, [&](const PersonCandidate& c) {
          return c.verifier_score < options.min_person_score;
        });
      }
      found = loc.persons;
    } else if (options.finder == PersonFinder::kBoxes) {
      out.finder = "boxes";
      loc = removeGround(frame.cloud, options.localize);
      for (std::size_t k = 0; k < frame.persons.size(); ++k) {
        if (!frame.persons[k].box) continue;
        found.push_back(personInBox(frame.cloud, loc, *frame.persons[k].box, options.localize));
        given_annotation.push_back(static_cast<int>(k));
      }
    } else {
      out.finder = "seeds";
      loc = removeGround(frame.cloud, options.localize);
      for (const auto& s : options.seeds)
        found.push_back(personAtSeed(frame.cloud, loc, s - frame.cloud.origin, options.localize));
    }
    out.ground_points = loc.stats.ground_points;
    for (std::size_t k = 0; k < found.size(); ++k) {
      verifier_scores.push_back(found[k].verifier_score);
      annotations.push_back(given_annotation.empty() ? matchAnnotation(frame, found[k])
                                                     : given_annotation[k]);
      crops.push_back(makeCrop(frame.cloud, loc, found[k], options.localize));
    }
    out.is_ground = std::move(loc.is_ground);
    out.clusters = std::move(loc.clusters);
  }
  out.localize_ms = msSince(start);
  const auto rec_start = Clock::now();
  out.persons.resize(crops.size());
  std::mutex progress_mutex;
  std::size_t done = 0;
  std::atomic<bool> stop{control.report({0, crops.size(), "reconstructing persons"})};
  control.pool().parallelFor(crops.size(), [&](std::size_t k) {
    PersonResult& r = out.persons[k];
    const int a = annotations[k];
    if (stop) {
      r.box = crops[k].box;
      r.num_points = static_cast<int>(crops[k].cloud.size());
      r.distance = crops[k].distance;
      r.engine = "none (cancelled)";
    } else {
      r = reconstructPerson(model, prior, crops[k],
                            a >= 0 ? &frame.persons[static_cast<std::size_t>(a)] : nullptr, nullptr,
                            options, control, network);
      if (r.fit.termination == Termination::kCancelled) stop = true;
      r.verifier_score = verifier_scores[k];
      if (r.reconstructed) r.person_score = personScore(r.verifier_score, r.explained_share);
    }
    r.id = static_cast<int>(k) + 1;
    const std::lock_guard lock(progress_mutex);
    if (control.report({++done, crops.size(), "reconstructing persons"})) stop = true;
  });
  if (stop || control.cancelled()) out.termination = Termination::kCancelled;
  if (options.min_person_score > 0 && options.finder == PersonFinder::kClusters &&
      !frame.single_person && out.termination != Termination::kCancelled) {
    std::erase_if(out.persons, [&](const PersonResult& p) {
      return p.reconstructed && p.person_score < options.min_person_score;
    });
  }
  out.reconstruct_ms = msSince(rec_start);
  return out;
}

nlohmann::json frameResultToJson(const FrameResult& r) {
  nlohmann::json persons = nlohmann::json::array();
  for (PersonResult p : r.persons) {
    // To the file's coordinates.
    p.box.center += r.origin;
    p.joints.rowwise() += r.origin.transpose();
    p.params.transl += r.origin;
    nlohmann::json j = {{"id", p.id},
                        {"box", boxToJson(p.box)},
                        {"num_points", p.num_points},
                        {"distance", p.distance},
                        {"engine", p.engine},
                        {"annotation_id", p.annotation_id},
                        {"seconds", p.seconds}};
    if (p.track_id >= 0) j["track_id"] = p.track_id;
    if (p.frame_params) {
      BodyParams own = *p.frame_params;
      own.transl += r.origin;
      j["frame_body"] = bodyParamsToJson(own);
    }
    if (p.reconstructed) {
      j.update(bodyParamsToJson(p.params));
      j["joints"] = jointsToJson(p.joints);
      j["self_check_mpere"] = p.self_check_mpere;
      j["person_score"] = p.person_score;
      j["verifier_score"] = p.verifier_score;
      j["explained_share"] = p.explained_share;
      if (p.network_confidence >= 0) j["network_confidence"] = p.network_confidence;
      j["fit"] = fitSummaryToJson(p.fit);
    }
    persons.push_back(j);
  }
  nlohmann::json candidates = nlohmann::json::array();
  for (FrameResult::SparseCandidate c : r.candidates) {
    c.box.center += r.origin;
    candidates.push_back(
        {{"box", boxToJson(c.box)}, {"num_points", c.num_points}, {"distance", c.distance}});
  }
  return {{"format", "hmr-run-frame"},
          {"version", kFrameResultVersion},
          {"id", r.id},
          {"source", r.source},
          {"reader", r.reader},
          {"finder", r.finder},
          {"body_model", r.body_model},
          {"termination", terminationName(r.termination)},
          {"origin", {r.origin.x(), r.origin.y(), r.origin.z()}},
          {"points", r.points},
          {"dropped_non_finite", r.dropped_non_finite},
          {"ground_points", r.ground_points},
          {"timings_ms",
           {{"read", r.read_ms},
            {"localize", r.localize_ms},
            {"reconstruct", r.reconstruct_ms},
            {"total", r.read_ms + r.localize_ms + r.reconstruct_ms}}},
          {"persons", persons},
          {"candidates", candidates}};
}

FrameResult frameResultFromJson(const nlohmann::json& j, const std::string& what) {
  if (!j.is_object() || !j.contains("format") || j.at("format") != "hmr-run-frame")
    throw InputError(what + ": not an hmr-run-frame result (key 'format')");
  const int version = jsonInt(j, "version", 0, what);
  if (version != kFrameResultVersion)
    throw InputError(
        fmt::format("{}: result version {} is not {}", what, version, kFrameResultVersion));
  FrameResult r;
  withJsonErrors(what, [&] {
    r.id = j.at("id").get<std::string>();
    r.source = j.at("source").get<std::string>();
    r.reader = j.at("reader").get<std::string>();
    r.finder = j.at("finder").get<std::string>();
    r.body_model = j.value("body_model", "");
    if (j.contains("origin")) {
      const auto& o = j.at("origin");
      if (!o.is_array() || o.size() != 3) throw InputError(what + ": 'origin' must be [x, y, z]");
      for (int c = 0; c < 3; ++c) r.origin[c] = o.at(static_cast<std::size_t>(c)).get<double>();
    }
    if (j.contains("termination")) {
      const std::string t = j.at("termination").get<std::string>();
      if (!terminationFromName(t)) throw InputError(what + ": unknown termination '" + t + "'");
      r.termination = *terminationFromName(t);
    }
    r.points = jsonCount(j.at("points"), what + ": key 'points'");
    r.dropped_non_finite =
        jsonCount(j.at("dropped_non_finite"), what + ": key 'dropped_non_finite'");
    r.ground_points = jsonCount(j.at("ground_points"), what + ": key 'ground_points'");
    const auto& t = j.at("timings_ms");
    r.read_ms = t.at("read").get<double>();
    r.localize_ms = t.at("localize").get<double>();
    r.reconstruct_ms = t.at("reconstruct").get<double>();
    for (const auto& p : j.at("persons")) {
      PersonResult q;
      q.id = jsonInt(p.at("id"), what + ": person key 'id'");
      q.box = boxFromJson(p.at("box"), fmt::format("{}: person {}", what, q.id));
      q.num_points = jsonInt(p.at("num_points"), what + ": person key 'num_points'");
      q.distance = p.at("distance").get<double>();
      q.engine = p.at("engine").get<std::string>();
      q.annotation_id = jsonInt(p.at("annotation_id"), what + ": person key 'annotation_id'");
      q.seconds = p.at("seconds").get<double>();
      q.track_id =
          p.contains("track_id") ? jsonInt(p.at("track_id"), what + ": person key 'track_id'") : -1;
      if (p.contains("frame_body")) {
        q.frame_params = bodyParamsFromJson(p.at("frame_body"),
                                            fmt::format("{}: person {} frame_body", what, q.id));
        q.frame_params->transl -= r.origin;
      }
      q.reconstructed = p.contains("joints");
      if (q.reconstructed) {
        q.params = bodyParamsFromJson(p, fmt::format("{}: person {}", what, q.id));
        q.joints = jointsFromJson(p.at("joints"), fmt::format("{}: person {}", what, q.id));
        q.self_check_mpere = p.at("self_check_mpere").get<double>();
        q.person_score = p.value("person_score", 0.0);
        q.verifier_score = p.value("verifier_score", -1.0);
        q.explained_share = p.value("explained_share", 0.0);
        q.network_confidence = p.value("network_confidence", -1.0);
        q.fit = fitSummaryFromJson(p.at("fit"), what + ": key 'fit'");
      }
      // Back to the frame's origin.
      q.box.center -= r.origin;
      q.joints.rowwise() -= r.origin.transpose();
      q.params.transl -= r.origin;
      r.persons.push_back(q);
    }
    for (const auto& c : j.value("candidates", nlohmann::json::array())) {
      FrameResult::SparseCandidate q;
      q.box = boxFromJson(c.at("box"), what + ": candidate");
      q.box.center -= r.origin;
      q.num_points = jsonInt(c.at("num_points"), what + ": candidate key 'num_points'");
      q.distance = c.at("distance").get<double>();
      r.candidates.push_back(q);
    }
  });
  return r;
}

}  // namespace hmr
