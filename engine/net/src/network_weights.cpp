// The weights file (format, body-model hash, config, modules) and the FLOP count per person.
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <Eigen/SparseCore>
#include <cmath>
#include <nlohmann/json.hpp>
#include <set>

#include "hmr/core/error.h"
#include "network.h"

namespace hmr::net {

void writeModule(torch::serialize::OutputArchive& archive, LidarHmrModule& module,
                 ShapeHead& shape_head, const NetConfig& config, const std::string& model_hash) {
  archive.write("format", c10::IValue(std::string(kWeightsFormat)));
  archive.write("body_model_hash", c10::IValue(model_hash));
  archive.write("config", c10::IValue(toJson(config).dump()));
  torch::serialize::OutputArchive sub;
  module->save(sub);
  archive.write("model", sub);
  if (shape_head) {
    torch::serialize::OutputArchive head;
    shape_head->save(head);
    archive.write("shape_head", head);
  }
}

NetConfig readWeightsHeader(torch::serialize::InputArchive& archive, const std::string& model_hash,
                            const std::string& what) {
  c10::IValue format, hash, config;
  if (!archive.try_read("format", format) || !format.isString() ||
      format.toStringRef() != kWeightsFormat)
    throw InputError(fmt::format("{}: not a LiDAR-HMR weights file (format '{}' expected)", what,
                                 kWeightsFormat));
  if (!archive.try_read("body_model_hash", hash) || !hash.isString() ||
      !archive.try_read("config", config) || !config.isString())
    throw InputError(fmt::format("{}: weights file without body_model_hash or config", what));
  if (hash.toStringRef() != model_hash)
    throw InputError(fmt::format(
        "{}: these weights were trained for another body model (hash {}, the loaded body model's "
        "is {}); load the body model they were made for or retrain with `hmr train`",
        what, hash.toStringRef(), model_hash));
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(config.toStringRef());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(fmt::format("{}: unreadable config: {}", what, e.what()));
  }
  return netConfigFromJson(j, what + ": config");
}

FlopCount countFlops(const NetConfig& c, const BodyTensors& body) {
  FlopCount f;
  const double n = c.num_points, k = c.neighbours, g = c.groups, d = c.token_dim;
  const auto gva = [&](double m, double ch) {
    return 2 * m * (3 * ch * ch + ch * ch + 4 * ch * ch) +        // q k v, proj, feed-forward
           2 * m * k * (3 * ch + ch * ch + ch * g + g * g + ch);  // pos enc, weights, sum
  };
  const auto attention = [&](double s) {
    return 2 * s * (3 * d * d + d * d + 4 * d * d) + 4 * s * s * d;
  };
  double m = n, prev = 0;
  f.prn += 2 * n * 3 * c.channels[0] + 6 * n * n;  // embed, kNN distances
  for (std::size_t s = 0; s < c.channels.size(); ++s) {
    const double ch = c.channels[s];
    if (s > 0) {
      m /= 4;  // a grid pool keeps about a quarter of the points (measured on synthetic crops)
      f.prn += 2 * m * 4 * prev * ch + 6 * m * m + 2 * 2 * m * ch * prev;  // down, kNN, up
      f.prn += gva(m * 4, prev);                                           // decoder block
    }
    f.prn += gva(m, ch);
    prev = ch;
  }
  const double c0 = c.channels[0];
  f.prn += 2 * n * (3 * c0 * 64 * 2 + 64 * 3 + 64 * 16);  // heads
  f.prn += 2 * n * kNetJoints * 3 * 2;                    // votes
  f.prn += 2 * attention(kNetJoints + c.point_tokens) + 2 * kNetJoints * (4 * d + 2 * d * d);
  const int top = static_cast<int>(body.levels.size()) - 1;
  if (c.mesh_head == "direct") {
    f.mrn = 2 * (2 * c0 + 3 * kNetJoints) * 256 + 2 * 256 * 3 * body.num_vertices;
  } else {
    f.mrn += 2 * 45 * body.levels[static_cast<std::size_t>(top)].num_vertices * (d + 3);
    for (int l = top; l >= 0; --l) {
      const auto& L = body.levels[static_cast<std::size_t>(l)];
      const double nv = L.num_vertices;
      if (nv <= c.attention_max_vertices) f.mrn += attention(nv + c.point_tokens);
      f.mrn += 2 * nv * 2 * d * d + 2 * static_cast<double>(L.adjacency._nnz()) * d;  // gcn
      f.mrn += 2 * nv * (d * 32 + 32 * 3);                                            // decoder
      if (l > 0) f.mrn += 2 * 2 * nv * d * d;                                         // children
    }
  }
  const double v = body.num_vertices, nb = body.num_betas;
  f.mesh_ik = 2 * v * 24 * 12 * 2 +                     // sets, removal of the other joints
              2 * (v / 16) * 24 * 3 * 3 * nb * 2 +      // shape design matrix
              2 * (3 * v / 16) * (nb + 3) * (nb + 3) +  // normal equations
              2 * v * (24 * 9 + 9 + 3 * nb + 24 * 3);   // skinning
  if (c.shape_head) {                                   // counted with MeshIK, whose betas it gives
    const double nc = body.levels.back().num_vertices, h = kShapeHidden;
    f.mesh_ik += 2 * static_cast<double>(shapeInputs(c, body)) * h + 2 * h * h + 2 * h * nb +
                 3 * nc * nc + 2 * n * kNetJoints * 5;
  }
  return f;
}

}  // namespace hmr::net
