#include "hmr/net/person_net.h"

#include <fmt/format.h>
#include <torch/torch.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <numeric>
#include <random>

#include "hmr/core/error.h"

namespace hmr {
namespace {

struct PointNetImpl : torch::nn::Module {
  std::vector<torch::nn::Linear> point, head;
  PointNetImpl(const PersonNetOptions& o, int features) {
    int in = 3;
    for (std::size_t k = 0; k < o.point_widths.size(); ++k) {
      point.push_back(
          register_module(fmt::format("point{}", k), torch::nn::Linear(in, o.point_widths[k])));
      in = o.point_widths[k];
    }
    in += features;
    std::vector<int> widths = o.head_widths;
    widths.push_back(1);
    for (std::size_t k = 0; k < widths.size(); ++k) {
      head.push_back(register_module(fmt::format("head{}", k), torch::nn::Linear(in, widths[k])));
      in = widths[k];
    }
  }
  // points B x N x 3, features B x F: logits B (the forward pass hmr/scene/verify.cpp runs).
  torch::Tensor forward(torch::Tensor points, torch::Tensor features) {
    torch::Tensor h = points;
    for (auto& l : point) h = torch::relu(l->forward(h));
    torch::Tensor x = torch::cat({std::get<0>(h.max(1)), features}, 1);
    for (std::size_t k = 0; k < head.size(); ++k) {
      x = head[k]->forward(x);
      if (k + 1 < head.size()) x = torch::relu(x);
    }
    return x.squeeze(1);
  }
};
TORCH_MODULE(PointNet);

void stack(const std::vector<PersonNetSample>& s, const std::vector<std::size_t>& idx,
           torch::Tensor& points, torch::Tensor& features, torch::Tensor& labels) {
  const auto n = static_cast<std::int64_t>(idx.size());
  const auto np = s[idx[0]].points.rows();
  const auto nf = static_cast<std::int64_t>(s[idx[0]].features.size());
  points = torch::empty({n, np, 3});
  features = torch::empty({n, nf});
  labels = torch::empty({n});
  auto pa = points.accessor<float, 3>();
  auto fa = features.accessor<float, 2>();
  auto la = labels.accessor<float, 1>();
  for (std::int64_t b = 0; b < n; ++b) {
    const PersonNetSample& x = s[idx[static_cast<std::size_t>(b)]];
    for (Eigen::Index i = 0; i < np; ++i)
      for (int c = 0; c < 3; ++c) pa[b][i][c] = x.points(i, c);
    for (std::int64_t f = 0; f < nf; ++f) fa[b][f] = x.features[static_cast<std::size_t>(f)];
    la[b] = static_cast<float>(x.label);
  }
}

void checkSamples(const std::vector<PersonNetSample>& s, const char* what, Eigen::Index points,
                  std::size_t features) {
  int persons = 0;
  for (const auto& x : s) {
    if (x.points.rows() != points || x.points.cols() != 3 || x.features.size() != features)
      throw InvariantError(fmt::format("trainPersonNet: {} samples differ in shape", what));
    persons += x.label == 1 ? 1 : 0;
  }
  if (persons == 0 || persons == static_cast<int>(s.size()))
    throw InputError(fmt::format(
        "person network training needs persons and non-persons in its {} split; found {} of {}",
        what, persons, s.size()));
}

nlohmann::json layersJson(const std::vector<torch::nn::Linear>& layers) {
  nlohmann::json list = nlohmann::json::array();
  for (const auto& l : layers) {
    const torch::Tensor w = l->weight.detach().contiguous(), b = l->bias.detach().contiguous();
    nlohmann::json rows = nlohmann::json::array();
    for (std::int64_t r = 0; r < w.size(0); ++r) {
      std::vector<float> row(static_cast<std::size_t>(w.size(1)));
      for (std::int64_t c = 0; c < w.size(1); ++c)
        row[static_cast<std::size_t>(c)] = w[r][c].item<float>();
      rows.push_back(row);
    }
    std::vector<float> bias(static_cast<std::size_t>(b.size(0)));
    for (std::int64_t r = 0; r < b.size(0); ++r)
      bias[static_cast<std::size_t>(r)] = b[r].item<float>();
    list.push_back({{"weight", rows}, {"bias", bias}});
  }
  return list;
}

double meanBce(const torch::Tensor& logits, const torch::Tensor& labels, double t) {
  return torch::binary_cross_entropy_with_logits(logits / t, labels).item<double>();
}

}  // namespace

std::string PersonNetOptions::Check() const {
  OptionCheck c;
  c.require(!point_widths.empty(), "point_widths", "hold at least one layer", 0.0);
  for (const int w : point_widths)
    c.require(w >= 1 && w <= 1024, "point_widths", "lie in [1, 1024]", w);
  for (const int w : head_widths)
    c.require(w >= 1 && w <= 1024, "head_widths", "lie in [1, 1024]", w);
  return c.require(epochs >= 1 && epochs <= 10000, "epochs", "lie in [1, 10000]", epochs)
      .require(batch >= 1 && batch <= 65536, "batch", "lie in [1, 65536]", batch)
      .require(lr > 0 && lr < 1, "lr", "lie in (0, 1)", lr)
      .require(weight_decay >= 0 && weight_decay < 1, "weight_decay", "lie in [0, 1)", weight_decay)
      .require(threads >= 1 && threads <= 256, "threads", "lie in [1, 256]", threads)
      .problem();
}

PersonNetResult trainPersonNet(const std::vector<PersonNetSample>& train,
                               const std::vector<PersonNetSample>& val, const PersonNetOptions& o,
                               const Control& control) {
  requireValid(o.Check(), "person network options");
  if (train.empty() || val.empty())
    throw InputError("person network training needs train and val samples");
  const Eigen::Index np = train[0].points.rows();
  const std::size_t nf = train[0].features.size();
  checkSamples(train, "train", np, nf);
  checkSamples(val, "val", np, nf);
  const auto start = std::chrono::steady_clock::now();
  at::set_num_threads(o.threads);
  torch::manual_seed(o.seed);
  PointNet net(o, static_cast<int>(nf));
  torch::optim::Adam adam(net->parameters(),
                          torch::optim::AdamOptions(o.lr).weight_decay(o.weight_decay));
  std::vector<std::size_t> order(train.size());
  std::iota(order.begin(), order.end(), 0);
  PersonNetResult result;
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    if (control.cancelled()) break;
    const double lr = o.lr * (epoch >= 0.85 * o.epochs ? 0.25 : epoch >= 0.6 * o.epochs ? 0.5 : 1);
    for (auto& g : adam.param_groups()) static_cast<torch::optim::AdamOptions&>(g.options()).lr(lr);
    std::mt19937_64 rng(o.seed * 1000003 + static_cast<std::uint64_t>(epoch));
    std::shuffle(order.begin(), order.end(), rng);
    double sum = 0;
    std::size_t seen = 0;
    net->train();
    for (std::size_t from = 0; from < order.size(); from += static_cast<std::size_t>(o.batch)) {
      const std::vector<std::size_t> idx(
          order.begin() + static_cast<std::ptrdiff_t>(from),
          order.begin() + static_cast<std::ptrdiff_t>(
                              std::min(order.size(), from + static_cast<std::size_t>(o.batch))));
      torch::Tensor points, features, labels;
      stack(train, idx, points, features, labels);
      adam.zero_grad();
      const torch::Tensor loss =
          torch::binary_cross_entropy_with_logits(net->forward(points, features), labels);
      loss.backward();
      adam.step();
      sum += loss.item<double>() * static_cast<double>(idx.size());
      seen += idx.size();
    }
    result.train_loss = sum / static_cast<double>(std::max<std::size_t>(seen, 1));
    control.report(Progress{static_cast<std::size_t>(epoch + 1), static_cast<std::size_t>(o.epochs),
                            fmt::format("epochs (loss {:.4f})", result.train_loss)});
  }
  // Temperature scaling on the held-out candidates: T minimising their mean BCE (golden section
  // on log T).
  torch::NoGradGuard no_grad;
  net->eval();
  std::vector<std::size_t> all(val.size());
  std::iota(all.begin(), all.end(), 0);
  torch::Tensor points, features, labels;
  stack(val, all, points, features, labels);
  const torch::Tensor logits = net->forward(points, features);
  double lo = std::log(0.05), hi = std::log(20.0);
  const double g = (std::sqrt(5.0) - 1) / 2;
  for (int it = 0; it < 60; ++it) {
    const double a = hi - g * (hi - lo), b = lo + g * (hi - lo);
    if (meanBce(logits, labels, std::exp(a)) < meanBce(logits, labels, std::exp(b)))
      hi = b;
    else
      lo = a;
  }
  result.temperature = std::exp(0.5 * (lo + hi));
  result.val_loss_before = meanBce(logits, labels, 1.0);
  result.val_loss_after = meanBce(logits, labels, result.temperature);
  result.point_net = nlohmann::json{{"points", np},
                                    {"point_layers", layersJson(net->point)},
                                    {"head_layers", layersJson(net->head)},
                                    {"temperature", result.temperature}}
                         .dump();
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace hmr
