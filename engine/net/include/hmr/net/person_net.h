#pragma once
// Training the person verifier's point network (hmr/scene/verify.h, "point_net"): a PointNet
// on a candidate's points in its own frame, with the hand-made features beside the pooled
// point features, trained with libtorch by binary cross-entropy on candidates from generated
// street scenes (the app draws them), then calibrated by temperature scaling on held-out ones.
// The result is the "point_net" JSON that hmr::PersonVerifier::setPointNet reads and runs.
#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "hmr/core/control.h"

namespace hmr {

struct PersonNetSample {
  Eigen::MatrixXf points;       // N x 3 (hmr::personNetInput)
  std::vector<float> features;  // the verifier's normalised features
  int label = 0;                // 1: a person
};

struct PersonNetOptions {
  std::vector<int> point_widths = {32, 64, 128};
  std::vector<int> head_widths = {64};
  int epochs = 30;
  int batch = 64;
  double lr = 1e-3;  // Adam; halved at 60% and 85% of the epochs
  double weight_decay = 1e-4;
  std::uint64_t seed = 1;
  int threads = 2;
  std::string Check() const;  // "" when valid, else what is wrong (hmr/core/error.h)
};

struct PersonNetResult {
  std::string point_net;  // the "point_net" JSON, serialised
  double temperature = 1;
  double train_loss = 0, val_loss_before = 0, val_loss_after = 0;  // mean BCE (val: T = 1, T)
  double seconds = 0;
};

// Trains on `train`, fits the temperature on `val` (both need persons and non-persons; all
// samples the same N and feature count). Progress counts epochs; cancelling stops after the
// epoch. Deterministic for a seed and thread count.
PersonNetResult trainPersonNet(const std::vector<PersonNetSample>& train,
                               const std::vector<PersonNetSample>& val,
                               const PersonNetOptions& options, const Control& control = {});

}  // namespace hmr
