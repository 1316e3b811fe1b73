#include <fmt/format.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numbers>
#include <thread>

#include "hmr/core/atomic_file.h"
#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/io/npy.h"
#include "hmr/sim/lidar.h"
#include "hmr/sim/synth.h"
#include "hmr/sim/world.h"

namespace hmr {
namespace {

constexpr double kRadToDeg = 180.0 / std::numbers::pi;

struct Box3 {
  Eigen::Vector3d lo, hi;
  bool contains(const Eigen::Vector3d& p) const {
    return (p.array() >= lo.array()).all() && (p.array() <= hi.array()).all();
  }
};

// Azimuth/elevation window (sensor frame, degrees) covering a world-frame box.
void windowFor(const Box3& box, const Eigen::Isometry3d& sensor_from_world, ScanOptions& o) {
  double az_lo = 1e9, az_hi = -1e9, el_lo = 1e9, el_hi = -1e9;
  for (int i = 0; i < 8; ++i) {
    const Eigen::Vector3d c((i & 1) ? box.hi.x() : box.lo.x(), (i & 2) ? box.hi.y() : box.lo.y(),
                            (i & 4) ? box.hi.z() : box.lo.z());
    const Eigen::Vector3d s = sensor_from_world * c;
    const double az = std::atan2(s.y(), s.x()) * kRadToDeg,
                 el = std::atan2(s.z(), s.head<2>().norm()) * kRadToDeg;
    az_lo = std::min(az_lo, az);
    az_hi = std::max(az_hi, az);
    el_lo = std::min(el_lo, el);
    el_hi = std::max(el_hi, el);
  }
  if (az_hi - az_lo > 180) {  // the box straddles the +-180 degree seam
    std::swap(az_lo, az_hi);
    az_hi += 360;
  }
  o.azimuth_min_deg = az_lo - 0.5;
  o.azimuth_max_deg = az_hi + 0.5;
  o.elevation_min_deg = el_lo - 0.5;
  o.elevation_max_deg = el_hi + 0.5;
}

Box3 boundsOf(const Points3& v, double margin) {
  Box3 b;
  b.lo = v.colwise().minCoeff().transpose().array() - margin;
  b.hi = v.colwise().maxCoeff().transpose().array() + margin;
  return b;
}

}  // namespace

std::string PersonSynthOptions::Check() const {
  return OptionCheck()
      .require(min_distance_m > 0.5, "min_distance_m", "be > 0.5", min_distance_m)
      .require(max_distance_m >= min_distance_m && max_distance_m <= 200, "max_distance_m",
               fmt::format("lie in [min_distance_m = {}, 200]", min_distance_m), max_distance_m)
      .require(occluder_probability >= 0 && occluder_probability <= 1, "occluder_probability",
               "lie in [0, 1]", occluder_probability)
      .require(min_points >= 0, "min_points", "be >= 0", min_points)
      .problem();
}

PersonSample synthesizePerson(const BodyModel& model, const PoseSampler& sampler,
                              const SensorModel& sensor, const PersonSynthOptions& options,
                              std::uint64_t seed) {
  const Eigen::Isometry3d world_from_sensor = sensor.worldFromSensor();
  const Eigen::Isometry3d sensor_from_world = world_from_sensor.inverse();
  const Ground flat;
  PersonSample s;
  for (int attempt = 0; attempt < 64; ++attempt) {
    std::mt19937_64 rng(mixSeed(seed, static_cast<std::uint64_t>(attempt)));
    const PoseSample pose = sampler.sample(rng);
    const double distance = uniformIn(rng, options.min_distance_m, options.max_distance_m);
    const double azimuth = uniformIn(rng, -std::numbers::pi, std::numbers::pi);
    const double heading = uniformIn(rng, 0, 2 * std::numbers::pi);
    const Eigen::Vector2d xy(distance * std::cos(azimuth), distance * std::sin(azimuth));
    const BodyParams world = placeBody(model, pose.params, heading, xy, flat);
    const BodyOutput body = model.forward(world);
    RayScene scene;
    const int person =
        scene.add(body.vertices, model.data().faces, true);  // a fast (low-quality) build: few rays
    const TriangleSoup ground = flat.mesh(xy, 4.0, 4.0, 0);
    scene.add(ground.vertices, ground.faces);
    std::vector<int> occluders;
    if (pose.activity == Activity::kSit) {  // a chair under the pelvis
      if (const auto chair = chairFor(body, heading, flat))
        occluders.push_back(scene.add(chair->vertices, chair->faces));
    }
    if (uniformIn(rng, 0, 1) < options.occluder_probability) {
      // Something between the sensor and the person: a car, a pole or a bush.
      const double along = uniformIn(rng, 0.3, 0.9) * distance;
      const double side = uniformIn(rng, -1.0, 1.0);
      const Eigen::Vector2d dir = xy.normalized(), normal(-dir.y(), dir.x());
      const Eigen::Vector2d at = along * dir + side * normal;
      const int kind = static_cast<int>(rng() % 3);
      const Eigen::Vector3d size =
          kind == 0   ? Eigen::Vector3d(uniformIn(rng, 3.8, 4.8), uniformIn(rng, 1.6, 1.9),
                                        uniformIn(rng, 1.3, 1.7))
          : kind == 1 ? Eigen::Vector3d(0.15, 0.15, uniformIn(rng, 2.5, 5))
                      : Eigen::Vector3d(uniformIn(rng, 0.6, 1.5), uniformIn(rng, 0.6, 1.5),
                                        uniformIn(rng, 0.5, 1.1));
      const TriangleSoup box =
          boxMesh(Eigen::Vector3d(at.x(), at.y(), 0), size, uniformIn(rng, 0, std::numbers::pi));
      occluders.push_back(scene.add(box.vertices, box.faces));
    }
    scene.commit();
    const Box3 crop = boundsOf(body.vertices, 0.2);
    ScanOptions scan;
    scan.noise = options.noise;
    windowFor(crop, sensor_from_world, scan);
    const std::uint64_t scan_seed = mixSeed(seed, 1000 + static_cast<std::uint64_t>(attempt));
    const LidarScan hits = scanScene(scene, sensor, world_from_sensor, scan_seed, scan);
    s.points.clear();
    int on_person = 0;
    for (std::size_t i = 0; i < hits.size(); ++i) {
      const bool mine = hits.object[i] == person;
      const bool clutter =
          std::find(occluders.begin(), occluders.end(), hits.object[i]) != occluders.end() &&
          crop.contains(world_from_sensor * hits.cloud.points[i].cast<double>());
      if (mine || clutter) s.points.push_back(hits.cloud.points[i]);
      on_person += mine ? 1 : 0;
    }
    s.occlusion = 0;
    if (!occluders.empty()) {
      for (const int o : occluders) scene.setEnabled(o, false);
      scene.commit();
      const LidarScan clear = scanScene(scene, sensor, world_from_sensor, scan_seed, scan);
      const auto visible = std::count(clear.object.begin(), clear.object.end(), person);
      s.occlusion =
          visible > 0
              ? std::max(0.0, 1.0 - static_cast<double>(on_person) / static_cast<double>(visible))
              : 0.0;
    }
    s.params =
        model.transformParams(world, sensor_from_world.linear(), sensor_from_world.translation());
    const BodyOutput in_sensor = model.forward(s.params);
    s.joints = in_sensor.joints;
    s.vertices = in_sensor.vertices;
    s.distance = distance;
    s.activity = pose.activity;
    s.source = pose.source;
    if (!s.points.empty()) {
      Eigen::Vector3f lo = s.points[0], hi = s.points[0];
      for (const auto& p : s.points) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      s.centre = 0.5f * (lo + hi);
    } else {
      s.centre = s.joints.row(0).transpose().cast<float>();
    }
    if (on_person >= options.min_points) break;
  }
  return s;
}

std::string PersonDatasetOptions::Check() const {
  return OptionCheck()
      .nested("person", person.Check())
      .require(count >= 1 && count <= 100'000'000, "count", "lie in [1, 100000000]", count)
      .require(val_fraction >= 0 && val_fraction <= 1, "val_fraction", "lie in [0, 1]",
               val_fraction)
      .require(shard_size >= 1, "shard_size", "be >= 1", shard_size)
      .problem();
}

const JsonFields<PersonSynthOptions>& personSynthOptionsFields() {
  static const JsonFields<PersonSynthOptions> fields =
      JsonFields<PersonSynthOptions>()
          .add("min_distance_m", &PersonSynthOptions::min_distance_m)
          .add("max_distance_m", &PersonSynthOptions::max_distance_m)
          .add("occluder_probability", &PersonSynthOptions::occluder_probability)
          .add("min_points", &PersonSynthOptions::min_points)
          .add("noise", &PersonSynthOptions::noise);
  return fields;
}

const JsonFields<PersonDatasetOptions>& personDatasetOptionsFields() {
  static const JsonFields<PersonDatasetOptions> fields =
      JsonFields<PersonDatasetOptions>()
          .addObject("person", &PersonDatasetOptions::person, personSynthOptionsFields())
          .add("count", &PersonDatasetOptions::count)
          .add("seed", &PersonDatasetOptions::seed)
          .add("val_fraction", &PersonDatasetOptions::val_fraction)
          .add("shard_size", &PersonDatasetOptions::shard_size)
          .add("vertices", &PersonDatasetOptions::vertices);
  return fields;
}

nlohmann::json toJson(const PersonSynthOptions& options) {
  nlohmann::json j;
  personSynthOptionsFields().write(options, j);
  return j;
}

PersonSynthOptions personSynthOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(personSynthOptionsFields(), json, what);
}

nlohmann::json toJson(const PersonDatasetOptions& options) {
  nlohmann::json j;
  personDatasetOptionsFields().write(options, j);
  return j;
}

PersonDatasetOptions personDatasetOptionsFromJson(const nlohmann::json& json,
                                                  const std::string& what) {
  return readOptionsJson(personDatasetOptionsFields(), json, what);
}

namespace {

class ShardWriter {
 public:
  ShardWriter(std::filesystem::path dir, std::string split, bool vertices)
      : dir_(std::move(dir)), split_(std::move(split)), vertices_(vertices) {}

  void add(PersonSample s, std::int64_t index) {
    samples_.push_back(std::move(s));
    indices_.push_back(index);
  }
  std::size_t pending() const { return samples_.size(); }

  // Writes the pending samples as the next shard; returns its index entry.
  nlohmann::json flush() {
    const std::size_t n = samples_.size();
    std::vector<std::int64_t> offsets{0};
    std::vector<float> points, centre, joints, vertices, distance, occlusion;
    std::vector<double> orient, body, betas, transl;
    std::vector<std::uint8_t> activity;
    std::size_t v = 0;
    for (const PersonSample& sample : samples_) {
      const PersonSample* s = &sample;
      for (const auto& p : s->points) points.insert(points.end(), {p.x(), p.y(), p.z()});
      offsets.push_back(static_cast<std::int64_t>(points.size() / 3));
      centre.insert(centre.end(), {s->centre.x(), s->centre.y(), s->centre.z()});
      for (int c = 0; c < 3; ++c) orient.push_back(s->params.pose(0, c));
      for (int k = 1; k < kNumJoints; ++k)
        for (int c = 0; c < 3; ++c) body.push_back(s->params.pose(k, c));
      for (int k = 0; k < 10; ++k)
        betas.push_back(k < s->params.betas.size() ? s->params.betas[k] : 0.0);
      for (int c = 0; c < 3; ++c) transl.push_back(s->params.transl[c]);
      for (int k = 0; k < kNumJoints; ++k)
        for (int c = 0; c < 3; ++c) joints.push_back(static_cast<float>(s->joints(k, c)));
      if (vertices_) {
        v = static_cast<std::size_t>(s->vertices.rows());
        for (Eigen::Index i = 0; i < s->vertices.size(); ++i)
          vertices.push_back(static_cast<float>(s->vertices.data()[i]));
      }
      distance.push_back(static_cast<float>(s->distance));
      occlusion.push_back(static_cast<float>(s->occlusion));
      activity.push_back(static_cast<std::uint8_t>(s->activity));
    }
    NpzArchive a;
    a["offsets"] = NpyArray::fromValues<std::int64_t>({n + 1}, offsets);
    a["points"] = NpyArray::fromValues<float>({points.size() / 3, 3}, points);
    a["centre"] = NpyArray::fromValues<float>({n, 3}, centre);
    a["global_orient"] = NpyArray::fromValues<double>({n, 3}, orient);
    a["body_pose"] = NpyArray::fromValues<double>({n, 69}, body);
    a["betas"] = NpyArray::fromValues<double>({n, 10}, betas);
    a["transl"] = NpyArray::fromValues<double>({n, 3}, transl);
    a["joints"] = NpyArray::fromValues<float>({n, kNumJoints, 3}, joints);
    if (vertices_) a["vertices"] = NpyArray::fromValues<float>({n, v, 3}, vertices);
    a["distance"] = NpyArray::fromValues<float>({n}, distance);
    a["occlusion"] = NpyArray::fromValues<float>({n}, occlusion);
    a["activity"] = NpyArray::fromValues<std::uint8_t>({n}, activity);
    a["index"] = NpyArray::fromValues<std::int64_t>({n}, indices_);
    const std::string file = fmt::format("{}/shard_{:05d}.npz", split_, shards_++);
    writeNpz(dir_ / file, a, false);
    samples_.clear();
    indices_.clear();
    return {{"file", file}, {"count", n}};
  }

 private:
  std::filesystem::path dir_;
  std::string split_;
  bool vertices_;
  int shards_ = 0;
  std::vector<PersonSample> samples_;
  std::vector<std::int64_t> indices_;
};

}  // namespace

DatasetSummary writePersonDataset(const std::filesystem::path& dir, const BodyModel& model,
                                  const PoseSampler& sampler, const SensorModel& sensor,
                                  const PersonDatasetOptions& options, const Control& control) {
  requireValid(options.Check(), "person dataset options");
  requireValid(sensor.Check(), fmt::format("sensor '{}'", sensor.name));
  const auto start = std::chrono::steady_clock::now();
  createDirectories(dir);
  DatasetSummary summary;
  ShardWriter train(dir, "train", options.vertices), val(dir, "val", options.vertices);
  nlohmann::json splits = {{"train", nlohmann::json::array()}, {"val", nlohmann::json::array()}};
  Executor& pool = control.pool();
  const int block = std::max(64, pool.threads() * 16);
  std::vector<PersonSample> samples;
  int written = 0;
  for (int first = 0; first < options.count; first += block) {
    if (control.report(Progress{static_cast<std::size_t>(first),
                                static_cast<std::size_t>(options.count), "synthesizing persons"})) {
      summary.termination = Termination::kCancelled;
      break;
    }
    const int n = std::min(block, options.count - first);
    samples.assign(static_cast<std::size_t>(n), PersonSample{});
    pool.parallelFor(static_cast<std::size_t>(n), [&](std::size_t i) {
      samples[i] = synthesizePerson(model, sampler, sensor, options.person,
                                    mixSeed(options.seed, static_cast<std::uint64_t>(first) + i));
    });
    written = first + n;
    for (int i = 0; i < n; ++i) {
      const std::int64_t index = first + i;
      const bool is_val =
          unitFromBits(mixSeed(options.seed ^ 0x5eedULL, static_cast<std::uint64_t>(index))) <
          options.val_fraction;
      ShardWriter& w = is_val ? val : train;
      (is_val ? summary.val : summary.train) += 1;
      summary.points_per_sample.push_back(
          static_cast<int>(samples[static_cast<std::size_t>(i)].points.size()));
      w.add(std::move(samples[static_cast<std::size_t>(i)]), index);
      if (static_cast<int>(w.pending()) >= options.shard_size)
        splits[is_val ? "val" : "train"].push_back(w.flush());
    }
  }
  if (summary.termination != Termination::kCancelled)
    control.report(Progress{static_cast<std::size_t>(written),
                            static_cast<std::size_t>(options.count), "synthesizing persons"});
  if (train.pending() > 0) splits["train"].push_back(train.flush());
  if (val.pending() > 0) splits["val"].push_back(val.flush());
  const nlohmann::json index = {{"format", "hmr-persons"},
                                {"version", 1},
                                {"sensor", sensorToJson(sensor)},
                                {"body_model", model.data().name},
                                {"seed", options.seed},
                                {"count", written},
                                {"options",
                                 {{"min_distance_m", options.person.min_distance_m},
                                  {"max_distance_m", options.person.max_distance_m},
                                  {"occluder_probability", options.person.occluder_probability},
                                  {"min_points", options.person.min_points},
                                  {"noise", options.person.noise},
                                  {"val_fraction", options.val_fraction},
                                  {"vertices", options.vertices}}},
                                {"splits", splits}};
  writeJsonFile(dir / "index.json", index);
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

namespace {

// One shard, decoded once into typed arrays (a training loop reads samples thousands of times
// a second; get() only indexes these).
struct DecodedShard {
  std::string file;
  std::vector<std::int64_t> offsets;
  std::vector<float> points, centre, joints, vertices, distance, occlusion;
  std::vector<double> orient, body, betas, transl;
  std::vector<std::uint8_t> activity;
  std::size_t count = 0, num_vertices = 0;
};

DecodedShard decodeShard(const std::filesystem::path& path, const std::string& file) {
  const NpzArchive a = readNpz(path);
  const std::string where = path.string();
  auto need = [&](const char* key) -> const NpyArray& { return requireKey(a, key, where); };
  DecodedShard d;
  d.file = file;
  d.offsets = need("offsets").values<std::int64_t>();
  d.points = need("points").values<float>();
  if (d.offsets.empty()) throw InputError(where + ": key 'offsets' is empty");
  d.count = d.offsets.size() - 1;
  for (std::size_t i = 0; i < d.count; ++i) {
    if (d.offsets[i] < 0 || d.offsets[i + 1] < d.offsets[i] ||
        static_cast<std::size_t>(d.offsets[i + 1]) * 3 > d.points.size())
      throw InputError(fmt::format("{}: offsets do not match the points", where));
  }
  d.centre = need("centre").values<float>();
  d.orient = need("global_orient").values<double>();
  d.body = need("body_pose").values<double>();
  d.betas = need("betas").values<double>();
  d.transl = need("transl").values<double>();
  d.joints = need("joints").values<float>();
  d.distance = need("distance").values<float>();
  d.occlusion = need("occlusion").values<float>();
  d.activity = need("activity").values<std::uint8_t>();
  if (a.count("vertices") > 0) {
    const NpyArray& va = a.at("vertices");
    if (va.shape.size() != 3 || va.shape[0] != d.count || va.shape[2] != 3)
      throw InputError(where + ": key 'vertices' must be (N, V, 3)");
    d.num_vertices = va.shape[1];
    d.vertices = va.values<float>();
  }
  const auto sized = [&](const char* key, std::size_t have, std::size_t per_sample) {
    if (have != d.count * per_sample)
      throw InputError(fmt::format("{}: key '{}' holds {} values, expected {} x {}", where, key,
                                   have, d.count, per_sample));
  };
  sized("centre", d.centre.size(), 3);
  sized("global_orient", d.orient.size(), 3);
  sized("body_pose", d.body.size(), 69);
  sized("betas", d.betas.size(), 10);
  sized("transl", d.transl.size(), 3);
  sized("joints", d.joints.size(), kNumJoints * 3);
  sized("distance", d.distance.size(), 1);
  sized("occlusion", d.occlusion.size(), 1);
  sized("activity", d.activity.size(), 1);
  return d;
}

}  // namespace

struct PersonDataset::Impl {
  std::filesystem::path dir;
  SensorModel sensor;
  std::map<std::string, std::vector<std::pair<std::string, std::size_t>>> shards;
  mutable std::mutex mutex;
  mutable std::shared_ptr<const DecodedShard> cached;
};

PersonDataset::PersonDataset() : impl_(std::make_unique<Impl>()) {}
PersonDataset::PersonDataset(PersonDataset&&) noexcept = default;
PersonDataset& PersonDataset::operator=(PersonDataset&&) noexcept = default;
PersonDataset::~PersonDataset() = default;

PersonDataset PersonDataset::open(const std::filesystem::path& dir) {
  const std::filesystem::path index_path = dir / "index.json";
  const nlohmann::json index = readJsonFile(index_path);
  PersonDataset d;
  d.impl_->dir = dir;
  withJsonErrors(index_path.string(), [&] {
    if (index.at("format") != "hmr-persons")
      throw InputError(index_path.string() + ": not an hmr-persons dataset");
    if (jsonInt(index.at("version"), index_path.string() + ": key 'version'") != 1) {
      throw InputError(fmt::format("{}: dataset version {} is not supported (1)",
                                   index_path.string(), index.at("version").dump()));
    }
    d.impl_->sensor = sensorFromJson(index.at("sensor"), index_path.string());
    for (const auto& [split, list] : index.at("splits").items()) {
      for (const auto& s : list)
        d.impl_->shards[split].emplace_back(
            s.at("file").get<std::string>(),
            jsonCount(s.at("count"), index_path.string() + ": shard count"));
    }
  });
  return d;
}

std::size_t PersonDataset::size(const std::string& split) const {
  const auto it = impl_->shards.find(split);
  if (it == impl_->shards.end()) return 0;
  std::size_t n = 0;
  for (const auto& s : it->second) n += s.second;
  return n;
}

const SensorModel& PersonDataset::sensor() const {
  return impl_->sensor;
}

PersonSample PersonDataset::get(const std::string& split, std::size_t i) const {
  const auto it = impl_->shards.find(split);
  if (it == impl_->shards.end() || i >= size(split)) {
    throw InputError(fmt::format("{}: no sample {} in split '{}' ({} samples)", impl_->dir.string(),
                                 i, split, size(split)));
  }
  std::size_t local = i;
  std::string file;
  for (const auto& [f, n] : it->second) {
    if (local < n) {
      file = f;
      break;
    }
    local -= n;
  }
  std::shared_ptr<const DecodedShard> shard;
  {
    std::lock_guard lock(impl_->mutex);
    if (!impl_->cached || impl_->cached->file != file)
      impl_->cached = std::make_shared<const DecodedShard>(decodeShard(impl_->dir / file, file));
    shard = impl_->cached;
  }
  const DecodedShard& d = *shard;
  if (local >= d.count)
    throw InputError(fmt::format("{}: holds {} samples, the index says more",
                                 (impl_->dir / file).string(), d.count));
  PersonSample s;
  const auto first = static_cast<std::size_t>(d.offsets[local]),
             last = static_cast<std::size_t>(d.offsets[local + 1]);
  s.points.reserve(last - first);
  for (std::size_t r = first; r < last; ++r)
    s.points.emplace_back(Eigen::Map<const Eigen::Vector3f>(d.points.data() + 3 * r));
  s.centre = Eigen::Map<const Eigen::Vector3f>(d.centre.data() + 3 * local);
  for (int c = 0; c < 3; ++c)
    s.params.pose(0, c) = d.orient[3 * local + static_cast<std::size_t>(c)];
  for (int k = 0; k < 69; ++k)
    s.params.pose(1 + k / 3, k % 3) = d.body[69 * local + static_cast<std::size_t>(k)];
  s.params.betas = Eigen::Map<const Eigen::VectorXd>(d.betas.data() + 10 * local, 10);
  s.params.transl = Eigen::Map<const Eigen::Vector3d>(d.transl.data() + 3 * local);
  s.joints = Eigen::Map<const Eigen::Matrix<float, kNumJoints, 3, Eigen::RowMajor>>(
                 d.joints.data() + kNumJoints * 3 * local)
                 .cast<double>();
  if (d.num_vertices > 0) {
    const auto v = static_cast<Eigen::Index>(d.num_vertices);
    s.vertices = Eigen::Map<const Eigen::Matrix<float, Eigen::Dynamic, 3, Eigen::RowMajor>>(
                     d.vertices.data() + d.num_vertices * 3 * local, v, 3)
                     .cast<double>();
  }
  s.distance = d.distance[local];
  s.occlusion = d.occlusion[local];
  s.activity = static_cast<Activity>(d.activity[local]);
  return s;
}

}  // namespace hmr
