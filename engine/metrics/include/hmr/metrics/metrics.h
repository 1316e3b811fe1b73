#pragma once
// Evaluation metrics of LiDAR-HMR (shared/spec/REFERENCE.md, "Metrics"). Inputs are N x 3 arrays
// in metres; results are in metres (MPJPE, PA-MPJPE, MPVPE) or unitless (MPERE).
//   MPJPE     mean_i |p_i - g_i|, no alignment
//   PA-MPJPE  MPJPE after the similarity transform (s, R, t) minimising sum |s R p_i + t - g_i|^2
//             (Umeyama; det R = +1 enforced, so reflections are never used)
//   MPVPE     mean over vertices of |v_i - g_i|, no alignment
//   MPERE     mean over faces of (1/3) sum over the face's edges of |l - l_gt| / l_gt
// Inputs of different sizes throw hmr::InputError.
#include <array>
#include <string>
#include <vector>

#include "hmr/core/types.h"

namespace hmr {

double mpjpe(const Points3& predicted, const Points3& truth);
double paMpjpe(const Points3& predicted, const Points3& truth);
double mpvpe(const Points3& predicted, const Points3& truth);

struct SimilarityTransform {
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
};
// The least-squares similarity transform mapping `from` onto `to` (Umeyama 1991).
SimilarityTransform alignSimilarity(const Points3& from, const Points3& to);

struct MpereResult {
  double value = 0;  // mean over the faces that were measured
  int faces_measured = 0;
  int faces_skipped = 0;               // faces with a zero-length ground-truth edge
  std::vector<int> zero_length_edges;  // (a, b) vertex pairs, flattened, of such edges
};
// Never divides by a zero-length ground-truth edge: a face containing one is skipped and the
// edge is reported.
MpereResult mpere(const Points3& predicted, const Points3& truth, const Faces3& faces);
// Per-face relative edge error (for colouring meshes); skipped faces get NaN.
std::vector<double> perFaceEdgeError(const Points3& predicted, const Points3& truth,
                                     const Faces3& faces);
// Per edge: the mesh's unique edges (a < b, in order of first appearance in the faces) and each
// one's relative length error |l - l_true| / l_true (NaN for a zero-length true edge), for
// drawing edges coloured by their error.
struct EdgeErrors {
  std::vector<std::array<int, 2>> edges;
  std::vector<double> error;
};
EdgeErrors perEdgeError(const Points3& predicted, const Points3& truth, const Faces3& faces);

}  // namespace hmr
