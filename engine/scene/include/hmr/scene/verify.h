#pragma once
// Verification of person candidates: is a cluster that has a person's size a person, or a tree
// trunk, a bush, a post, a parked bicycle, a piece of fence or facade?
//
// Shape features of a candidate's points (heights above the ground under it, its footprint,
// the spread of its points per fifth of its height and in its top tenth: a head is narrower
// than a cut tree trunk; principal-axis ratios; density for its distance) feed a logistic
// classifier with squared terms, trained by `hmr train-verifier` on generated street scenes
// (people against street clutter) and shipped in resources/person_verifier.json:
//   {"format": "hmr-person-verifier", "version": 1, "features": [names],
//    "mean": [...], "scale": [...], "weights": [...] (linear terms, then squared ones),
//    "bias": b, "trained_on": {...}}
// Version 2 adds a learned point network, trained by `hmr train-verifier` on the same scenes
// (hmr-net; libtorch trains it, and this file runs it in Eigen, so every program can):
//   "point_net": {"points": N, "point_layers": [{"weight": [[out x in]], "bias": [out]}, ...],
//                 "head_layers": [...], "temperature": T}
// It sees the candidate's points in the candidate's frame (personNetInput: centred on the box,
// z above the ground, turned so that the sensor lies along -x; N of them, subsampled or repeated
// in a fixed order): point layers Linear + ReLU each, the maximum over the points, then with the
// 23 normalised features (the z-scores above, clamped to +-8) the head layers (Linear + ReLU, the
// last Linear alone) give a logit; P(person) = sigmoid(logit / T), T fitted on held-out scenes
// (temperature scaling) so that the probabilities are calibrated.
// A candidate's score is the classifier's probability that it is a person: the point network's
// when the file has one, else the logistic one.
#include <Eigen/Core>
#include <array>
#include <filesystem>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "hmr/scene/localize.h"

namespace hmr {

inline constexpr int kVerifierFeatures = 23;
using VerifierFeatures = std::array<double, kVerifierFeatures>;
const std::array<const char*, kVerifierFeatures>& verifierFeatureNames();

// The features of a candidate (its points in `cloud`; heights above candidate.ground_z).
VerifierFeatures verifierFeatures(const PointCloud& cloud, const PersonCandidate& candidate);

// The point network's input: N points of the candidate in its frame (see the top), as N x 3.
Eigen::MatrixXf personNetInput(const PointCloud& cloud, const PersonCandidate& candidate, int n);

class PersonVerifier {
 public:
  struct Layer {             // of the point network
    Eigen::MatrixXf weight;  // out x in
    Eigen::VectorXf bias;
  };
  // P(person) in [0, 1]: the logistic classifier's.
  double score(const VerifierFeatures& features) const;
  // P(person) of a candidate: the point network's when there is one, else the logistic one's.
  double score(const PointCloud& cloud, const PersonCandidate& candidate) const;
  // The point network's P(person) from a candidate's features and personNetInput(netPoints()).
  double score(const VerifierFeatures& features, const Eigen::MatrixXf& net_input) const;
  bool learned() const { return net_points_ > 0; }
  int netPoints() const { return net_points_; }
  // The normalised features the point network's head takes (z-scores clamped to +-8).
  std::array<double, kVerifierFeatures> normalised(const VerifierFeatures& features) const;
  // The point network, as JSON ("point_net" above), added to this verifier.
  void setPointNet(const nlohmann::json& point_net, const std::string& what);
  nlohmann::json toJson() const;
  // Throws hmr::InputError naming `what` and the field.
  static PersonVerifier fromJson(const nlohmann::json& json, const std::string& what);
  static PersonVerifier load(const std::filesystem::path& file);
  void save(const std::filesystem::path& file, const nlohmann::json& trained_on) const;

  // L2-regularised logistic regression (Newton's method) on labelled rows (label 1 = person).
  // Throws hmr::InputError when a class has no rows.
  static PersonVerifier train(const std::vector<VerifierFeatures>& rows,
                              const std::vector<int>& labels, double l2 = 1e-2);

 private:
  static constexpr int kTerms = 2 * kVerifierFeatures;
  std::array<double, kTerms> terms(const VerifierFeatures& f) const;
  VerifierFeatures mean_{}, scale_ = [] {
    VerifierFeatures one;
    one.fill(1);
    return one;
  }();
  std::array<double, kTerms> weights_{};
  double bias_ = 0;
  std::vector<Layer> point_layers_, head_layers_;
  int net_points_ = 0;  // 0: no point network
  double temperature_ = 1;
};

// Scores every candidate of `found` (PersonCandidate::verifier_score).
void scoreCandidates(const PointCloud& cloud, const PersonVerifier& verifier, Localization& found);

}  // namespace hmr
