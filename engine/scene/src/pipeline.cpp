#include "hmr/scene/pipeline.h"

#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <thread>

#include "hmr/body/rotation.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/metrics/metrics.h"
#include "hmr/body/rotation.h"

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

struct Job {
  PersonCandidate candidate;
  std::vector<Eigen::Vector3f> points;
  const PersonAnnotation* annotation = nullptr;
  int annotation_index = -1;
};

PersonResult reconstruct(const BodyModel& model, const PosePrior* prior, const Job& job,
                         const PipelineOptions& options, int id) {
  const auto start = Clock::now();
  PersonResult r;
  r.id = id;
  r.box = job.candidate.box;
  r.num_points = static_cast<int>(job.points.size());
  r.distance = job.candidate.distance;
  r.annotation_id = job.annotation != nullptr ? job.annotation->id : -1;
  if (r.num_points < options.min_points) {
    r.engine = "none (too few points)";
    return r;
  }
  const std::vector<Eigen::Vector3f> points =
      resamplePoints(job.points, static_cast<std::size_t>(options.engine_points),
                     mixSeed(static_cast<std::uint64_t>(id), 11), false);
  KeypointSet keypoints;
  if (options.use_keypoints && job.annotation != nullptr) keypoints = job.annotation->keypoints;
  FitResult best;
  bool have = false;
  if (keypoints.count() >= 5) {
    best = fitBody(model, prior, keypoints, points, options.fit);
    have = true;
  } else {
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const auto& p : points) c += p.cast<double>();
    c /= static_cast<double>(points.size());
    const Eigen::Vector3d j0 =
        model.restJoints(Eigen::VectorXd::Zero(model.numBetas())).row(0).transpose();
    const double facing = std::atan2(-c.y(), -c.x());
    // Start from the prior's most common pose (arms down), not the T-pose: points only pull
    // the surface towards them, so arms held out where no points are would stay out.
    Eigen::VectorXd body_pose = Eigen::VectorXd::Zero(kBodyPoseDims);
    if (prior != nullptr) {
      int heaviest = 0;
      for (int m = 1; m < prior->numComponents(); ++m) {
        if (prior->weight(m) > prior->weight(heaviest)) heaviest = m;
      }
      body_pose = prior->mean(heaviest);
    }
    for (int k = 0; k < options.heading_starts; ++k) {
      BodyParams init;
      init.betas = Eigen::VectorXd::Zero(model.numBetas());
      for (int q = 0; q < kBodyPoseDims; ++q) init.pose(1 + q / 3, q % 3) = body_pose[q];
      const double heading = facing + 2 * std::numbers::pi * k / options.heading_starts;
      init.pose.row(0) = matrixToAxisAngle(worldFromModelRotation(heading)).transpose();
      init.transl = c - j0;
      FitResult f = fitBody(model, prior, keypoints, points, options.fit, &init);
      if (!have || f.summary.final_cost < best.summary.final_cost) best = std::move(f);
      have = true;
    }
  }
  r.reconstructed = true;
  r.params = best.params;
  r.joints = best.body.joints;
  r.fit = best.summary;
  r.engine = keypoints.count() > 0 ? "smplify-cloud+keypoints" : "smplify-cloud";
  BodyParams rest;
  rest.betas = best.params.betas;
  r.self_check_mpere =
      mpere(best.body.vertices, model.forward(rest).vertices, model.data().faces).value;
  r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return r;
}

nlohmann::json boxToJson(const Box3& b) {
  return {{"center", {b.center.x(), b.center.y(), b.center.z()}},
          {"size", {b.size.x(), b.size.y(), b.size.z()}},
          {"yaw", b.yaw}};
}

}  // namespace

bool PipelineOptions::Check() const {
  localize.Check();
  fit.Check();
  if (heading_starts < 1 || heading_starts > 16)
    throw InputError(fmt::format("heading starts {} must lie in [1, 16]", heading_starts));
  if (engine_points < 16 || engine_points > 100000)
    throw InputError(fmt::format("engine points {} must lie in [16, 100000]", engine_points));
  if (threads < 1 || threads > 256) throw InputError("threads must lie in [1, 256]");
  if (finder == PersonFinder::kSeeds && seeds.empty())
    throw InputError("the seed finder needs at least one seed point");
  return true;
}

FrameResult processFrame(const Frame& frame, const BodyModel& model, const PosePrior* prior,
                         const PipelineOptions& options) {
  options.Check();
  FrameResult out;
  out.source = frame.source.string();
  out.reader = frame.reader;
  out.points = frame.cloud.size();
  out.dropped_non_finite = frame.dropped_non_finite;
  const auto start = Clock::now();
  std::vector<Job> jobs;
  if (frame.single_person) {
    out.finder = "segmented";
    Job job;
    job.candidate.indices.resize(frame.cloud.size());
    for (std::size_t i = 0; i < frame.cloud.size(); ++i)
      job.candidate.indices[i] = static_cast<int>(i);
    Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = -lo;
    for (const auto& p : frame.cloud.points) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
    if (!frame.cloud.points.empty()) {
      job.candidate.box.center = (0.5f * (lo + hi)).cast<double>();
      job.candidate.box.size = (hi - lo).cast<double>();
      job.candidate.distance = job.candidate.box.center.head<2>().norm();
    }
    job.points = frame.cloud.points;
    if (!frame.persons.empty()) {
      job.annotation = &frame.persons.front();
      job.annotation_index = 0;
    }
    jobs.push_back(std::move(job));
  } else {
    Localization loc;
    std::vector<PersonCandidate> found;
    std::vector<int> given_annotation;
    if (options.finder == PersonFinder::kClusters) {
      out.finder = "clusters";
      loc = localizePersons(frame.cloud, options.localize);
      found = loc.persons;
    } else if (options.finder == PersonFinder::kBoxes) {
      out.finder = "boxes";
      loc = removeGround(frame.cloud, options.localize);
      for (std::size_t k = 0; k < frame.persons.size(); ++k) {
        if (!frame.persons[k].box) continue;
        found.push_back(personInBox(frame.cloud, loc, *frame.persons[k].box, options.localize));
        given_annotation.push_back(static_cast<int>(k));
      }
      if (found.empty())
        throw InputError(out.source + ": --find boxes, but the frame has no person boxes");
    } else {
      out.finder = "seeds";
      loc = removeGround(frame.cloud, options.localize);
      for (const auto& s : options.seeds)
        found.push_back(personAtSeed(frame.cloud, loc, s, options.localize));
    }
    out.ground_points = loc.stats.ground_points;
    for (std::size_t k = 0; k < found.size(); ++k) {
      Job job;
      job.candidate = found[k];
      job.annotation_index =
          given_annotation.empty() ? matchAnnotation(frame, found[k]) : given_annotation[k];
      if (job.annotation_index >= 0)
        job.annotation = &frame.persons[static_cast<std::size_t>(job.annotation_index)];
      job.points = makeCrop(frame.cloud, loc, found[k], options.localize).points;
      jobs.push_back(std::move(job));
    }
  }
  out.localize_ms = msSince(start);
  const auto rec_start = Clock::now();
  out.persons.resize(jobs.size());
  std::atomic<std::size_t> next{0};
  std::exception_ptr failure;
  std::mutex failure_mutex;
  auto worker = [&] {
    for (std::size_t k; (k = next++) < jobs.size();) {
      try {
        out.persons[k] = reconstruct(model, prior, jobs[k], options, static_cast<int>(k) + 1);
      } catch (...) {
        const std::lock_guard lock(failure_mutex);
        failure = std::current_exception();
      }
    }
  };
  std::vector<std::thread> pool;
  const int n = std::min<int>(options.threads, static_cast<int>(jobs.size()));
  for (int t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  out.reconstruct_ms = msSince(rec_start);
  return out;
}

nlohmann::json frameResultToJson(const FrameResult& r) {
  nlohmann::json persons = nlohmann::json::array();
  for (const PersonResult& p : r.persons) {
    nlohmann::json j = {{"id", p.id},
                        {"box", boxToJson(p.box)},
                        {"num_points", p.num_points},
                        {"distance", p.distance},
                        {"engine", p.engine},
                        {"annotation_id", p.annotation_id},
                        {"seconds", p.seconds}};
    if (p.reconstructed) {
      j.update(bodyParamsToJson(p.params));
      nlohmann::json joints = nlohmann::json::array();
      for (int q = 0; q < kNumJoints; ++q)
        joints.push_back({p.joints(q, 0), p.joints(q, 1), p.joints(q, 2)});
      j["joints"] = joints;
      j["self_check_mpere"] = p.self_check_mpere;
      j["fit"] = {{"termination", p.fit.termination},
                  {"iterations", p.fit.iterations},
                  {"final_cost", p.fit.final_cost}};
    }
    persons.push_back(j);
  }
  return {{"format", "hmr-run-frame"},
          {"version", kFrameResultVersion},
          {"id", r.id},
          {"source", r.source},
          {"reader", r.reader},
          {"finder", r.finder},
          {"body_model", r.body_model},
          {"points", r.points},
          {"dropped_non_finite", r.dropped_non_finite},
          {"ground_points", r.ground_points},
          {"timings_ms",
           {{"read", r.read_ms},
            {"localize", r.localize_ms},
            {"reconstruct", r.reconstruct_ms},
            {"total", r.read_ms + r.localize_ms + r.reconstruct_ms}}},
          {"persons", persons}};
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
      for (int k = 0; k < 3; ++k) {
        q.box.center[k] = p.at("box").at("center").at(static_cast<std::size_t>(k)).get<double>();
        q.box.size[k] = p.at("box").at("size").at(static_cast<std::size_t>(k)).get<double>();
      }
      q.box.yaw = p.at("box").at("yaw").get<double>();
      q.num_points = jsonInt(p.at("num_points"), what + ": person key 'num_points'");
      q.distance = p.at("distance").get<double>();
      q.engine = p.at("engine").get<std::string>();
      q.annotation_id = jsonInt(p.at("annotation_id"), what + ": person key 'annotation_id'");
      q.seconds = p.at("seconds").get<double>();
      q.reconstructed = p.contains("joints");
      if (q.reconstructed) {
        q.params = bodyParamsFromJson(p, fmt::format("{}: person {}", what, q.id));
        const auto& joints = p.at("joints");
        if (!joints.is_array() || joints.size() != kNumJoints)
          throw InputError(
              fmt::format("{}: person {}: 'joints' must hold 24 [x, y, z]", what, q.id));
        for (int a = 0; a < kNumJoints; ++a) {
          for (int b = 0; b < 3; ++b)
            q.joints(a, b) = joints.at(static_cast<std::size_t>(a))
                                 .at(static_cast<std::size_t>(b))
                                 .get<double>();
        }
        q.self_check_mpere = p.at("self_check_mpere").get<double>();
        q.fit.termination = p.at("fit").at("termination").get<std::string>();
        q.fit.iterations = jsonInt(p.at("fit").at("iterations"), what + ": key 'fit.iterations'");
        q.fit.final_cost = p.at("fit").at("final_cost").get<double>();
      }
      r.persons.push_back(q);
    }
  });
  return r;
}

}  // namespace hmr
