#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numbers>

#include "hmr/body/keypoints.h"
#include "hmr/body/rotation.h"
#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/frame/frame.h"
#include "hmr/io/json_file.h"
#include "hmr/io/point_cloud.h"
#include "hmr/sim/lidar.h"
#include "hmr/sim/synth.h"
#include "hmr/sim/world.h"

namespace hmr {
namespace {

constexpr double kFrameTime = 0.1;  // 10 Hz, one revolution per frame

// A person in the scene: walking along `heading` with a clip, or standing in a procedural pose.
struct Walker {
  const PoseClip* clip = nullptr;
  Eigen::Matrix3d align = Eigen::Matrix3d::Identity();  // turns the clip's travel to +z
  double speed = 0;                                     // m/s
  double phase = 0;                                     // s into the clip at frame 0
  bool mirror = false;
  BodyParams still;  // pose when not walking
  Activity activity = Activity::kStand;
  Eigen::VectorXd betas;
  double heading = 0;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();
  int object = -1;
  // Idle motion of a standing person (SceneSynthOptions::idle_motion): a slow turn (rad/s), a
  // sway of the pelvis (metres) and a right-arm gesture (radians), each a slow oscillation.
  double turn_rate = 0, sway_m = 0, gesture_rad = 0, idle_phase = 0;

  double headingAt(double t) const { return heading + turn_rate * t; }

  BodyParams poseAt(double t) const {
    BodyParams p = still;
    if (clip != nullptr) {
      const auto n = static_cast<long>(clip->frames.size());
      const long f = static_cast<long>(std::floor((t + phase) * clip->fps)) % n;
      p = clip->frames[static_cast<std::size_t>(f)];
      p.pose.row(0) =
          matrixToAxisAngle(align * axisAngleToMatrix(p.pose.row(0).transpose())).transpose();
      if (mirror) p = mirrorParams(p);
    }
    if (clip == nullptr && gesture_rad != 0) {  // SMPL joints 17, 19: right shoulder, elbow
      const double s = std::sin(2 * std::numbers::pi * 0.4 * t + idle_phase);
      p.pose(17, 2) += gesture_rad * (0.5 + 0.5 * s);
      p.pose(19, 1) += gesture_rad * s;
    }
    p.transl.setZero();
    p.betas = betas;
    return p;
  }
  Eigen::Vector2d positionAt(double t) const {
    const Eigen::Vector2d sway(std::sin(2 * std::numbers::pi * 0.25 * t + idle_phase),
                               std::cos(2 * std::numbers::pi * 0.2 * t + idle_phase));
    return start + speed * t * Eigen::Vector2d(std::cos(heading), std::sin(heading)) +
           sway_m * sway;
  }
};

std::vector<const PoseClip*> travellingClips(const MotionLibrary* motions) {
  std::vector<const PoseClip*> out;
  if (motions == nullptr) return out;
  for (const PoseClip& c : motions->clips()) {
    const Eigen::Vector3d travel = c.frames.back().transl - c.frames.front().transl;
    const double seconds = static_cast<double>(c.frames.size()) / c.fps;
    if (c.frames.size() > 10 && Eigen::Vector2d(travel.x(), travel.z()).norm() / seconds > 0.4)
      out.push_back(&c);
  }
  return out;
}

}  // namespace

std::string SceneSynthOptions::Check() const {
  return OptionCheck()
      .require(persons >= 0 && persons <= 100, "persons", "lie in [0, 100]", persons)
      .require(crossings >= 0, "crossings", "be >= 0", crossings)
      .require(groups >= 0, "groups", "be >= 0", groups)
      .require(2 * (crossings + groups) <= persons, "crossings",
               fmt::format("and groups take 2 persons each (persons = {})", persons),
               crossings + groups)
      .require(frames >= 1 && frames <= 100000, "frames", "lie in [1, 100000]", frames)
      .require(min_distance_m > 1, "min_distance_m", "be > 1", min_distance_m)
      .require(max_distance_m > min_distance_m && max_distance_m < 150, "max_distance_m",
               fmt::format("lie in (min_distance_m = {}, 150)", min_distance_m), max_distance_m)
      .problem();
}

const JsonFields<SceneSynthOptions>& sceneSynthOptionsFields() {
  static const JsonFields<SceneSynthOptions> fields =
      JsonFields<SceneSynthOptions>()
          .add("persons", &SceneSynthOptions::persons)
          .add("frames", &SceneSynthOptions::frames)
          .add("seed", &SceneSynthOptions::seed)
          .add("min_distance_m", &SceneSynthOptions::min_distance_m)
          .add("max_distance_m", &SceneSynthOptions::max_distance_m)
          .add("noise", &SceneSynthOptions::noise)
          .add("crossings", &SceneSynthOptions::crossings)
          .add("groups", &SceneSynthOptions::groups)
          .add("idle_motion", &SceneSynthOptions::idle_motion)
          .addEnum("clutter", &SceneSynthOptions::clutter,
                   {{SceneClutter::kNone, "none"},
                    {SceneClutter::kBoxes, "boxes"},
                    {SceneClutter::kStreet, "street"}});
  return fields;
}

nlohmann::json toJson(const SceneSynthOptions& options) {
  nlohmann::json j;
  sceneSynthOptionsFields().write(options, j);
  return j;
}

SceneSynthOptions sceneSynthOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(sceneSynthOptionsFields(), json, what);
}

SceneSummary writeScene(const std::filesystem::path& dir, const BodyModel& model,
                        const MotionLibrary* motions, const SensorModel& sensor,
                        const SceneSynthOptions& options, const Control& control) {
  requireValid(options.Check(), "scene options");
  requireValid(sensor.Check(), fmt::format("sensor '{}'", sensor.name));
  const auto start_time = std::chrono::steady_clock::now();
  createDirectories(dir);
  std::mt19937_64 rng(mixSeed(options.seed, 77));
  const Ground ground(rng, 0.03, 0.06, 0.02);
  const Eigen::Isometry3d world_from_sensor = [&] {
    Eigen::Isometry3d t = sensor.worldFromSensor();
    t.translation().z() += ground.height(0, 0);
    return t;
  }();
  const Eigen::Isometry3d sensor_from_world = world_from_sensor.inverse();

  RayScene scene;
  std::vector<float> reflectivity;
  const TriangleSoup g = ground.mesh(Eigen::Vector2d::Zero(), 70.0, 2.0, mixSeed(options.seed, 5));
  scene.add(g.vertices, g.faces);
  reflectivity.push_back(0.3f);

  // People first, so clutter can keep clear of them.
  const auto clips = travellingClips(motions);
  const PoseSampler still_sampler(nullptr, model.numBetas());
  std::vector<Walker> walkers;
  // A walker on `clip`: its travel turned to the heading, its speed, a random phase and side.
  const auto walkOn = [&](Walker& w, const PoseClip* clip) {
    w.clip = clip;
    const Eigen::Vector3d travel = clip->frames.back().transl - clip->frames.front().transl;
    const double seconds = static_cast<double>(clip->frames.size()) / clip->fps;
    w.align = Eigen::AngleAxisd(-std::atan2(travel.x(), travel.z()), Eigen::Vector3d::UnitY())
                  .toRotationMatrix();
    w.speed = Eigen::Vector2d(travel.x(), travel.z()).norm() / seconds;
    w.phase = uniformIn(rng, 0, seconds);
    w.mirror = uniformIn(rng, 0, 1) < 0.5;
    w.activity = Activity::kClip;
  };
  const auto anyClip = [&] { return clips[static_cast<std::size_t>(rng() % clips.size())]; };
  const auto direction = [](double h) { return Eigen::Vector2d(std::cos(h), std::sin(h)); };
  const double mid_time = 0.5 * options.frames * kFrameTime;
  // Pairs first: crossings, then groups (without motions, they are placed as anyone else).
  const int paired =
      clips.empty() ? 0 : 2 * std::min(options.crossings + options.groups, options.persons / 2);
  for (int k = 0; k < options.persons; ++k) {
    Walker w;
    const bool crossing = k < paired && k / 2 < options.crossings;
    if (k < paired && k % 2 == 1) {  // the second of a pair
      const Walker& first = walkers.back();
      w.betas = still_sampler.sample(rng).params.betas;
      if (crossing) {
        // Through the first one's mid-sequence position from another direction, at its time.
        w.heading =
            first.heading + (uniformIn(rng, 0, 1) < 0.5 ? 1 : -1) *
                                uniformIn(rng, std::numbers::pi / 3, 5 * std::numbers::pi / 6);
        walkOn(w, anyClip());
        w.start = first.positionAt(mid_time) - w.speed * mid_time * direction(w.heading);
      } else {
        // Beside the first one, at its pace (the same motion, another phase).
        w.heading = first.heading;
        walkOn(w, first.clip);
        w.speed = first.speed;
        const double side = (uniformIn(rng, 0, 1) < 0.5 ? 1 : -1) * uniformIn(rng, 0.7, 0.9);
        w.start = first.start + side * direction(first.heading + std::numbers::pi / 2);
      }
    } else if (k < paired) {  // the first of a pair
      w.heading = uniformIn(rng, 0, 2 * std::numbers::pi);
      w.betas = still_sampler.sample(rng).params.betas;
      walkOn(w, anyClip());
      const double d = uniformIn(rng, options.min_distance_m + 2, options.max_distance_m - 2),
                   a = uniformIn(rng, -std::numbers::pi, std::numbers::pi);
      // A crossing pair meets at (d, a) mid-sequence; a group starts there.
      const Eigen::Vector2d at(d * std::cos(a), d * std::sin(a));
      w.start = crossing ? Eigen::Vector2d(at - w.speed * mid_time * direction(w.heading)) : at;
    } else {
      for (int tries = 0; tries < 100; ++tries) {
        const double d = uniformIn(rng, options.min_distance_m, options.max_distance_m),
                     a = uniformIn(rng, -std::numbers::pi, std::numbers::pi);
        w.start = Eigen::Vector2d(d * std::cos(a), d * std::sin(a));
        bool clear = true;
        for (const Walker& o : walkers) clear = clear && (o.start - w.start).norm() > 1.2;
        if (clear) break;
      }
      w.heading = uniformIn(rng, 0, 2 * std::numbers::pi);
      const PoseSample shape = still_sampler.sample(rng);
      w.betas = shape.params.betas;
      if (!clips.empty() && uniformIn(rng, 0, 1) < 0.7) {
        walkOn(w, anyClip());
      } else {
        w.still = shape.params;
        w.activity = shape.activity;
        if (options.idle_motion && w.activity != Activity::kSit) {
          const bool turning = w.activity == Activity::kTurn;
          w.turn_rate = uniformIn(rng, -1, 1) * (turning ? 0.4 : 0.05);
          w.sway_m = uniformIn(rng, 0.01, 0.03);
          w.gesture_rad = w.activity == Activity::kGesture ? 0.5 : uniformIn(rng, 0, 0.15);
          w.idle_phase = uniformIn(rng, 0, 2 * std::numbers::pi);
        }
      }
    }
    const BodyParams p = placeBody(model, w.poseAt(0), w.heading, w.start, ground);
    const BodyOutput body = model.forward(p);
    w.object = scene.add(body.vertices, model.data().faces, true);
    reflectivity.push_back(0.5f);
    if (w.activity == Activity::kSit) {  // a seated person gets a chair (they do not move)
      if (const auto chair = chairFor(body, w.heading, ground)) {
        scene.add(chair->vertices, chair->faces);
        reflectivity.push_back(0.4f);
      }
    }
    walkers.push_back(std::move(w));
  }
  // Is the footprint (a segment of half_length along yaw, widened by radius) clear of every
  // person's start and end?
  auto clearOfPeople = [&](const Eigen::Vector2d& at, double radius, double half_length = 0,
                           double yaw = 0) {
    const Eigen::Vector2d u(std::cos(yaw), std::sin(yaw));
    auto far = [&](const Eigen::Vector2d& p) {
      const double t = std::clamp((p - at).dot(u), -half_length, half_length);
      return (p - (at + t * u)).norm() >= radius;
    };
    for (const Walker& w : walkers) {
      if (!far(w.start) || !far(w.positionAt(options.frames * kFrameTime))) return false;
    }
    return at.norm() > 3.0;
  };
  auto addMesh = [&](const TriangleSoup& m, float refl) {
    scene.add(m.vertices, m.faces);
    reflectivity.push_back(refl);
  };
  auto addBox = [&](const Eigen::Vector2d& at, const Eigen::Vector3d& size, double yaw,
                    float refl) {
    addMesh(
        boxMesh(Eigen::Vector3d(at.x(), at.y(), ground.height(at.x(), at.y()) - 0.05), size, yaw),
        refl);
  };
  if (options.clutter == SceneClutter::kBoxes) {
    const int cars = 5 + static_cast<int>(rng() % 11), poles = 5 + static_cast<int>(rng() % 11),
              walls = 1 + static_cast<int>(rng() % 3);
    for (int i = 0; i < cars + poles + walls; ++i) {
      for (int tries = 0; tries < 50; ++tries) {
        const bool car = i < cars, pole = !car && i < cars + poles;
        const double d = uniformIn(rng, car ? 6 : 4, car ? 45 : 40),
                     a = uniformIn(rng, -std::numbers::pi, std::numbers::pi);
        const Eigen::Vector2d at(d * std::cos(a), d * std::sin(a));
        if (!clearOfPeople(at, car ? 3.5 : 1.5)) continue;
        if (car) {
          addBox(at,
                 {uniformIn(rng, 3.9, 4.9), uniformIn(rng, 1.7, 1.9), uniformIn(rng, 1.35, 1.7)},
                 uniformIn(rng, 0, std::numbers::pi), 0.7f);
        } else if (pole) {
          addBox(at, {0.2, 0.2, uniformIn(rng, 3, 7)}, 0, 0.4f);
        } else {
          addBox(at * (uniformIn(rng, 25, 45) / d),
                 {uniformIn(rng, 10, 30), 0.3, uniformIn(rng, 2, 4)}, a + std::numbers::pi / 2,
                 0.35f);
        }
        break;
      }
    }
  } else if (options.clutter == SceneClutter::kStreet) {
    // Kind, how many (lo, hi), distance range, reflectivity.
    struct Kind {
      StreetObject kind;
      int lo, hi;
      double near, far;
      float refl;
    };
    static const Kind kinds[] = {{StreetObject::kCar, 5, 12, 6, 45, 0.7f},
                                 {StreetObject::kTree, 4, 12, 4, 40, 0.25f},
                                 {StreetObject::kBush, 3, 10, 3.5, 35, 0.25f},
                                 {StreetObject::kHedge, 0, 2, 5, 35, 0.25f},
                                 {StreetObject::kSignPost, 2, 6, 3.5, 35, 0.6f},
                                 {StreetObject::kLampPost, 2, 6, 4, 40, 0.4f},
                                 {StreetObject::kBicycle, 1, 5, 3.5, 30, 0.4f},
                                 {StreetObject::kBench, 0, 3, 3.5, 30, 0.35f},
                                 {StreetObject::kBollard, 2, 10, 3.5, 30, 0.4f},
                                 {StreetObject::kFence, 0, 2, 5, 35, 0.35f},
                                 {StreetObject::kFacade, 1, 3, 18, 40, 0.35f}};
    for (const Kind& k : kinds) {
      const int count =
          k.lo + static_cast<int>(rng() % static_cast<std::uint64_t>(k.hi - k.lo + 1));
      const StreetFootprint foot = streetObjectFootprint(k.kind);
      for (int i = 0; i < count; ++i) {
        for (int tries = 0; tries < 50; ++tries) {
          const double d = uniformIn(rng, k.near, k.far),
                       a = uniformIn(rng, -std::numbers::pi, std::numbers::pi);
          const Eigen::Vector2d at(d * std::cos(a), d * std::sin(a));
          // Facades and fences run across the line of sight, like the street's edges.
          const double yaw = k.kind == StreetObject::kFacade || k.kind == StreetObject::kFence
                                 ? a + std::numbers::pi / 2 + uniformIn(rng, -0.3, 0.3)
                                 : uniformIn(rng, 0, 2 * std::numbers::pi);
          if (!clearOfPeople(at, foot.radius + 0.6, foot.half_length, yaw)) continue;
          addMesh(streetObject(k.kind, at, yaw, ground, rng), k.refl);
          break;
        }
      }
    }
  }

  SceneSummary summary;
  for (int f = 0; f < options.frames; ++f) {
    const double t = f * kFrameTime;
    std::vector<BodyParams> world_params;
    std::vector<BodyOutput> bodies;
    for (const Walker& w : walkers) {
      world_params.push_back(
          placeBody(model, w.poseAt(t), w.headingAt(t), w.positionAt(t), ground));
      bodies.push_back(model.forward(world_params.back()));
      scene.update(w.object, bodies.back().vertices);
    }
    scene.commit();
    ScanOptions scan;
    scan.noise = options.noise;
    scan.executor = &control.pool();
    scan.reflectivity = reflectivity;
    LidarScan hits = scanScene(scene, sensor, world_from_sensor,
                               mixSeed(options.seed, 1000 + static_cast<std::uint64_t>(f)), scan);
    PointCloud cloud = std::move(hits.cloud);
    cloud.label.resize(cloud.size(), 0);
    std::vector<int> counts(walkers.size(), 0);
    for (std::size_t i = 0; i < hits.object.size(); ++i) {
      for (std::size_t k = 0; k < walkers.size(); ++k) {
        if (hits.object[i] == walkers[k].object) {
          cloud.label[i] = static_cast<std::uint32_t>(k + 1);
          ++counts[k];
        }
      }
    }
    nlohmann::json persons = nlohmann::json::array();
    for (std::size_t k = 0; k < walkers.size(); ++k) {
      const BodyParams in_sensor = model.transformParams(
          world_params[k], sensor_from_world.linear(), sensor_from_world.translation());
      const BodyOutput out = model.forward(in_sensor);
      // The box, aligned with the heading.
      const double heading = walkers[k].headingAt(t);
      const Eigen::Matrix3d yaw =
          Eigen::AngleAxisd(heading, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      const Points3 local = out.vertices * yaw;  // rows: yaw^T v
      const Eigen::Vector3d lo = local.colwise().minCoeff().transpose(),
                            hi = local.colwise().maxCoeff().transpose();
      Box3 box;
      box.center = yaw * (0.5 * (lo + hi));
      box.size = hi - lo;
      box.yaw = heading;
      nlohmann::json j = bodyParamsToJson(in_sensor);
      j["id"] = k + 1;
      j["box"] = boxToJson(box);
      j["num_points"] = counts[k];
      j["distance"] = out.joints.row(0).head<2>().norm();
      j["activity"] = activityName(walkers[k].activity);
      j["joints"] = jointsToJson(out.joints);
      persons.push_back(j);
      summary.person_points.push_back(counts[k]);
    }
    const std::string stem = fmt::format("frame_{:06d}", f);
    writePcd(dir / (stem + ".pcd"), cloud);
    writeJsonFile(dir / (stem + ".gt.json"),
                  {{"frame", f}, {"sensor", sensor.name}, {"persons", persons}});
    ++summary.frames;
    if (control.report(Progress{static_cast<std::size_t>(f + 1),
                                static_cast<std::size_t>(options.frames), "synthesizing frames"})) {
      if (f + 1 < options.frames) summary.termination = Termination::kCancelled;
      break;
    }
  }
  writeJsonFile(dir / "scene.json", {{"format", "hmr-scene"},
                                     {"version", 1},
                                     {"sensor", sensorToJson(sensor)},
                                     {"seed", options.seed},
                                     {"frames", summary.frames},
                                     {"persons", options.persons},
                                     {"clutter", toJson(options)["clutter"]},
                                     {"frame_time_s", kFrameTime}});
  summary.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_time).count();
  return summary;
}

}  // namespace hmr
