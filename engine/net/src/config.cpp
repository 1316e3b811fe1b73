// Net and training configurations, the body-model hash and crop resampling (no libtorch here).
#include <fmt/format.h>

#include <algorithm>
#include <cstring>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"
#include "hmr/net/net_config.h"

namespace hmr {
namespace {

template <class T, class V>
JsonFields<T>& addVector(JsonFields<T>& fields, const std::string& key, std::vector<V> T::*member) {
  return fields.addCustom(
      key, [member](const T& t, nlohmann::json& v) { v = t.*member; },
      [member](const nlohmann::json& v, T& t, const std::string& what, const std::string& path) {
        if (!v.is_array())
          throw InputError(fmt::format("{}: key '{}' must be an array", what, path));
        std::vector<V> out;
        for (std::size_t i = 0; i < v.size(); ++i) {
          V x{};
          detail::jsonGet(v[i], x, detail::jsonWhere(what, fmt::format("{}[{}]", path, i)));
          out.push_back(x);
        }
        t.*member = out;
      });
}

const JsonFields<NetConfig>& netFields() {
  static const JsonFields<NetConfig> fields = [] {
    JsonFields<NetConfig> f;
    f.add("num_points", &NetConfig::num_points).add("point_tokens", &NetConfig::point_tokens);
    addVector(f, "channels", &NetConfig::channels);
    addVector(f, "grid_m", &NetConfig::grid_m);
    f.add("neighbours", &NetConfig::neighbours)
        .add("groups", &NetConfig::groups)
        .add("token_dim", &NetConfig::token_dim)
        .add("heads", &NetConfig::heads)
        .add("attention_max_vertices", &NetConfig::attention_max_vertices)
        .add("embed_max_vertices", &NetConfig::embed_max_vertices)
        .add("vote_keep", &NetConfig::vote_keep)
        .add("vote_min_mass", &NetConfig::vote_min_mass)
        .add("ik_pose_sweeps", &NetConfig::ik_pose_sweeps)
        .add("ik_shape_rounds", &NetConfig::ik_shape_rounds)
        .add("ik_polish_iterations", &NetConfig::ik_polish_iterations)
        .add("ik_vertex_sigma_m", &NetConfig::ik_vertex_sigma_m)
        .add("ik_joint_sigma_m", &NetConfig::ik_joint_sigma_m)
        .add("ik_shape_weight", &NetConfig::ik_shape_weight)
        .add("ik_pose_weight", &NetConfig::ik_pose_weight)
        .add("ik_prior_shape_weight", &NetConfig::ik_prior_shape_weight)
        .add("flip_test", &NetConfig::flip_test)
        .add("mesh_head", &NetConfig::mesh_head)
        .add("shape_head", &NetConfig::shape_head);
    return f;
  }();
  return fields;
}

const JsonFields<TrainDataConfig>& dataFields() {
  static const JsonFields<TrainDataConfig> fields = [] {
    JsonFields<TrainDataConfig> f;
    addVector(f, "sensors", &TrainDataConfig::sensors);
    f.add("min_distance_m", &TrainDataConfig::min_distance_m)
        .add("max_distance_m", &TrainDataConfig::max_distance_m)
        .add("perturb_beams_deg", &TrainDataConfig::perturb_beams_deg)
        .add("perturb_azimuth", &TrainDataConfig::perturb_azimuth)
        .add("perturb_mount_m", &TrainDataConfig::perturb_mount_m)
        .add("max_dropout", &TrainDataConfig::max_dropout)
        .add("split", &TrainDataConfig::split)
        .add("random_sensors", &TrainDataConfig::random_sensors)
        .add("max_ring_dropout", &TrainDataConfig::max_ring_dropout)
        .add("perturb_pitch_deg", &TrainDataConfig::perturb_pitch_deg)
        .add("perturb_roll_deg", &TrainDataConfig::perturb_roll_deg)
        .add("occluder_probability", &TrainDataConfig::occluder_probability)
        .add("ground_points", &TrainDataConfig::ground_points)
        .add("min_points", &TrainDataConfig::min_points);
    return f;
  }();
  return fields;
}

const JsonFields<TrainConfig>& trainFields() {
  static const JsonFields<TrainConfig> fields = [] {
    JsonFields<TrainConfig> f;
    f.addObject("net", &TrainConfig::net, netFields())
        .addObject("data", &TrainConfig::data, dataFields())
        .add("seed", &TrainConfig::seed)
        .add("threads", &TrainConfig::threads)
        .add("prn_steps", &TrainConfig::prn_steps)
        .add("e2e_steps", &TrainConfig::e2e_steps)
        .add("prn_batch", &TrainConfig::prn_batch)
        .add("e2e_batch", &TrainConfig::e2e_batch)
        .add("lr", &TrainConfig::lr)
        .add("e2e_lr", &TrainConfig::e2e_lr)
        .add("e2e_prn_gradient", &TrainConfig::e2e_prn_gradient)
        .add("e2e_prn_gradient_ramp", &TrainConfig::e2e_prn_gradient_ramp)
        .add("shape_steps", &TrainConfig::shape_steps)
        .add("shape_batch", &TrainConfig::shape_batch)
        .add("shape_lr", &TrainConfig::shape_lr);
    addVector(f, "lr_halve_at", &TrainConfig::lr_halve_at);
    f.add("checkpoint_steps", &TrainConfig::checkpoint_steps)
        .add("checkpoint_minutes", &TrainConfig::checkpoint_minutes)
        .add("log_steps", &TrainConfig::log_steps)
        .add("val_steps", &TrainConfig::val_steps)
        .add("val_samples", &TrainConfig::val_samples);
    return f;
  }();
  return fields;
}

}  // namespace

std::string NetConfig::Check() const {
  OptionCheck c;
  c.require(num_points >= 16 && num_points <= 65536, "num_points", "lie in [16, 65536]", num_points)
      .require(point_tokens >= 1 && point_tokens <= num_points, "point_tokens",
               "lie in [1, num_points]", point_tokens)
      .require(channels.size() == grid_m.size() + 1 && !channels.empty(), "channels",
               "have one entry more than grid_m", static_cast<double>(channels.size()))
      .require(neighbours >= 1 && neighbours <= 64, "neighbours", "lie in [1, 64]", neighbours)
      .require(groups >= 1, "groups", "be >= 1", groups)
      .require(token_dim >= 4 && heads >= 1 && token_dim % heads == 0, "token_dim",
               "be >= 4 and divisible by heads", token_dim)
      .require(attention_max_vertices >= 0, "attention_max_vertices", "be >= 0",
               attention_max_vertices)
      .require(embed_max_vertices >= 0, "embed_max_vertices", "be >= 0", embed_max_vertices)
      .require(vote_keep > 0 && vote_keep < 1, "vote_keep", "lie in (0, 1)", vote_keep)
      .require(vote_min_mass >= 0, "vote_min_mass", "be >= 0", vote_min_mass)
      .require(ik_pose_sweeps >= 1, "ik_pose_sweeps", "be >= 1", ik_pose_sweeps)
      .require(ik_shape_rounds >= 0, "ik_shape_rounds", "be >= 0", ik_shape_rounds)
      .require(ik_polish_iterations >= 0, "ik_polish_iterations", "be >= 0", ik_polish_iterations)
      .require(ik_vertex_sigma_m > 0, "ik_vertex_sigma_m", "be > 0", ik_vertex_sigma_m)
      .require(ik_joint_sigma_m > 0, "ik_joint_sigma_m", "be > 0", ik_joint_sigma_m)
      .require(ik_shape_weight >= 0, "ik_shape_weight", "be >= 0", ik_shape_weight)
      .require(ik_pose_weight >= 0, "ik_pose_weight", "be >= 0", ik_pose_weight)
      .require(ik_prior_shape_weight >= 0, "ik_prior_shape_weight", "be >= 0",
               ik_prior_shape_weight)
      .require(mesh_head == "mrn" || mesh_head == "direct", "mesh_head", "be mrn or direct",
               mesh_head);
  for (std::size_t i = 0; i < channels.size(); ++i)
    c.require(channels[i] >= groups && channels[i] % groups == 0, fmt::format("channels[{}]", i),
              "be a multiple of groups", channels[i]);
  for (std::size_t i = 0; i < grid_m.size(); ++i)
    c.require(grid_m[i] > 0, fmt::format("grid_m[{}]", i), "be > 0", grid_m[i]);
  return c.problem();
}

std::string TrainDataConfig::Check() const {
  return OptionCheck()
      .require(!sensors.empty(), "sensors", "name at least one sensor", 0.0)
      .require(min_distance_m > 0 && max_distance_m >= min_distance_m, "min_distance_m",
               "be > 0 and <= max_distance_m", min_distance_m)
      .require(perturb_beams_deg >= 0, "perturb_beams_deg", "be >= 0", perturb_beams_deg)
      .require(perturb_azimuth >= 0 && perturb_azimuth < 1, "perturb_azimuth", "lie in [0, 1)",
               perturb_azimuth)
      .require(perturb_mount_m >= 0, "perturb_mount_m", "be >= 0", perturb_mount_m)
      .require(max_dropout >= 0 && max_dropout < 1, "max_dropout", "lie in [0, 1)", max_dropout)
      .require(split == "subject" || split == "index-fifth", "split",
               "be \"subject\" or \"index-fifth\"", split)
      .require(random_sensors >= 0 && random_sensors <= 1, "random_sensors", "lie in [0, 1]",
               random_sensors)
      .require(max_ring_dropout >= 0 && max_ring_dropout < 1, "max_ring_dropout", "lie in [0, 1)",
               max_ring_dropout)
      .require(perturb_pitch_deg >= 0 && perturb_pitch_deg <= 30, "perturb_pitch_deg",
               "lie in [0, 30]", perturb_pitch_deg)
      .require(perturb_roll_deg >= 0 && perturb_roll_deg <= 30, "perturb_roll_deg",
               "lie in [0, 30]", perturb_roll_deg)
      .require(occluder_probability >= 0 && occluder_probability <= 1, "occluder_probability",
               "lie in [0, 1]", occluder_probability)
      .require(ground_points >= 0 && ground_points <= 1, "ground_points", "lie in [0, 1]",
               ground_points)
      .require(min_points >= 1, "min_points", "be >= 1", min_points)
      .problem();
}

std::string TrainConfig::Check() const {
  OptionCheck c;
  c.nested("net", net.Check())
      .nested("data", data.Check())
      .require(threads >= 1 && threads <= 256, "threads", "lie in [1, 256]", threads)
      .require(prn_steps >= 0, "prn_steps", "be >= 0", prn_steps)
      .require(e2e_steps >= 0, "e2e_steps", "be >= 0", e2e_steps)
      .require(prn_batch >= 1, "prn_batch", "be >= 1", prn_batch)
      .require(e2e_batch >= 1, "e2e_batch", "be >= 1", e2e_batch)
      .require(lr > 0, "lr", "be > 0", lr)
      .require(e2e_lr > 0, "e2e_lr", "be > 0", e2e_lr)
      .require(e2e_prn_gradient >= 0 && e2e_prn_gradient <= 1, "e2e_prn_gradient", "lie in [0, 1]",
               e2e_prn_gradient)
      .require(e2e_prn_gradient_ramp >= 0 && e2e_prn_gradient_ramp <= 1, "e2e_prn_gradient_ramp",
               "lie in [0, 1]", e2e_prn_gradient_ramp)
      .require(shape_steps >= 0, "shape_steps", "be >= 0", shape_steps)
      .require(shape_steps == 0 || net.shape_head, "shape_steps",
               "be 0 unless net.shape_head is true (stage 3 trains that head)", shape_steps)
      .require(shape_batch >= 1, "shape_batch", "be >= 1", shape_batch)
      .require(shape_lr > 0, "shape_lr", "be > 0", shape_lr)
      .require(checkpoint_steps >= 1, "checkpoint_steps", "be >= 1", checkpoint_steps)
      .require(checkpoint_minutes > 0, "checkpoint_minutes", "be > 0", checkpoint_minutes)
      .require(log_steps >= 1, "log_steps", "be >= 1", log_steps)
      .require(val_steps >= 1, "val_steps", "be >= 1", val_steps)
      .require(val_samples >= 0, "val_samples", "be >= 0", val_samples);
  for (std::size_t i = 0; i < lr_halve_at.size(); ++i)
    c.require(lr_halve_at[i] >= 0 && lr_halve_at[i] <= 1, fmt::format("lr_halve_at[{}]", i),
              "lie in [0, 1]", lr_halve_at[i]);
  return c.problem();
}

nlohmann::json toJson(const NetConfig& config) {
  nlohmann::json j;
  netFields().write(config, j);
  return j;
}
NetConfig netConfigFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(netFields(), json, what);
}
nlohmann::json toJson(const TrainConfig& config) {
  nlohmann::json j;
  trainFields().write(config, j);
  return j;
}
TrainConfig trainConfigFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(trainFields(), json, what);
}

std::string bodyModelHash(const BodyModel& model) {
  const BodyModelData& d = model.data();
  std::uint64_t h = mixSeed(0x6c696461722d686dULL, static_cast<std::uint64_t>(d.v_template.rows()));
  for (Eigen::Index i = 0; i < d.v_template.size(); ++i) {
    // Rounded to 1e-7 m so that a float round trip of the template does not change the hash.
    const auto q = static_cast<std::int64_t>(std::llround(d.v_template.data()[i] * 1e7));
    h = mixSeed(h, static_cast<std::uint64_t>(q));
  }
  h = mixSeed(h, static_cast<std::uint64_t>(d.faces.rows()));
  for (Eigen::Index i = 0; i < d.faces.size(); ++i)
    h = mixSeed(h, static_cast<std::uint64_t>(d.faces.data()[i]));
  return fmt::format("{:016x}", h);
}

std::vector<int> resampleIndices(std::size_t n, std::size_t count, std::uint64_t seed) {
  check(n >= 1, "resampleIndices: no points");
  std::mt19937_64 rng(seed);
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  std::vector<int> out;
  out.reserve(count);
  if (n >= count) {
    // Partial Fisher-Yates: the first `count` of a deterministic shuffle.
    for (std::size_t i = 0; i < count; ++i) {
      const std::size_t j = i + static_cast<std::size_t>(rng() % (n - i));
      std::swap(all[i], all[j]);
      out.push_back(all[i]);
    }
  } else {
    deterministicShuffle(all.begin(), all.end(), rng);
    out = all;
    while (out.size() < count) out.push_back(static_cast<int>(rng() % n));
  }
  return out;
}

}  // namespace hmr
