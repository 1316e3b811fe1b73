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
// A candidate's score is the classifier's probability that it is a person.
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

class PersonVerifier {
 public:
  // P(person) in [0, 1].
  double score(const VerifierFeatures& features) const;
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
  VerifierFeatures mean_{}, scale_{};
  std::array<double, kTerms> weights_{};
  double bias_ = 0;
};

// Scores every candidate of `found` (PersonCandidate::verifier_score).
void scoreCandidates(const PointCloud& cloud, const PersonVerifier& verifier, Localization& found);

}  // namespace hmr
