#include "hmr/metrics/metrics.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <cmath>
#include <limits>
#include <unordered_set>

#include "hmr/core/error.h"
#include "hmr/core/procrustes.h"

namespace hmr {
namespace {

void checkSameShape(const Points3& a, const Points3& b, const char* what) {
  if (a.rows() != b.rows() || a.rows() == 0) {
    throw InputError(
        fmt::format("{}: predicted has {} points, ground truth {} (need equal, non-zero)", what,
                    a.rows(), b.rows()));
  }
}

}  // namespace

double mpjpe(const Points3& predicted, const Points3& truth) {
  checkSameShape(predicted, truth, "MPJPE");
  return (predicted - truth).rowwise().norm().mean();
}

double mpvpe(const Points3& predicted, const Points3& truth) {
  checkSameShape(predicted, truth, "MPVPE");
  return (predicted - truth).rowwise().norm().mean();
}

SimilarityTransform alignSimilarity(const Points3& from, const Points3& to) {
  checkSameShape(from, to, "alignSimilarity");
  const Eigen::RowVector3d mf = from.colwise().mean(), mt = to.colwise().mean();
  const Points3 a = from.rowwise() - mf, b = to.rowwise() - mt;
  const Eigen::Matrix3d h = a.transpose() * b;  // sum of from_i to_i^T
  SimilarityTransform t;
  t.rotation = procrustesRotation(h);
  const double var = a.squaredNorm();
  t.scale = var > 0 ? (t.rotation * h).trace() / var : 1.0;
  t.translation = mt.transpose() - t.scale * t.rotation * mf.transpose();
  return t;
}

double paMpjpe(const Points3& predicted, const Points3& truth) {
  const SimilarityTransform t = alignSimilarity(predicted, truth);
  const Points3 aligned =
      ((t.scale * predicted * t.rotation.transpose()).rowwise() + t.translation.transpose());
  return mpjpe(aligned, truth);
}

std::vector<double> perFaceEdgeError(const Points3& predicted, const Points3& truth,
                                     const Faces3& faces) {
  checkSameShape(predicted, truth, "MPERE");
  if (faces.size() > 0 && (faces.minCoeff() < 0 || faces.maxCoeff() >= truth.rows())) {
    throw InputError("MPERE: a face index is outside the vertex range");
  }
  std::vector<double> out(static_cast<std::size_t>(faces.rows()));
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    double sum = 0;
    bool ok = true;
    for (int k = 0; k < 3; ++k) {
      const int a = faces(f, k), b = faces(f, (k + 1) % 3);
      const double gt = (truth.row(a) - truth.row(b)).norm();
      if (gt == 0.0) {
        ok = false;
        break;
      }
      sum += std::abs((predicted.row(a) - predicted.row(b)).norm() - gt) / gt;
    }
    out[static_cast<std::size_t>(f)] = ok ? sum / 3.0 : std::numeric_limits<double>::quiet_NaN();
  }
  return out;
}

EdgeErrors perEdgeError(const Points3& predicted, const Points3& truth, const Faces3& faces) {
  checkSameShape(predicted, truth, "MPERE");
  if (faces.size() > 0 && (faces.minCoeff() < 0 || faces.maxCoeff() >= truth.rows())) {
    throw InputError("MPERE: a face index is outside the vertex range");
  }
  EdgeErrors out;
  std::unordered_set<std::uint64_t> seen;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int a = faces(f, k), b = faces(f, (k + 1) % 3);
      if (a > b) std::swap(a, b);
      if (!seen.insert((static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b))
               .second)
        continue;
      const double gt = (truth.row(a) - truth.row(b)).norm();
      out.edges.push_back({a, b});
      out.error.push_back(gt == 0.0
                              ? std::numeric_limits<double>::quiet_NaN()
                              : std::abs((predicted.row(a) - predicted.row(b)).norm() - gt) / gt);
    }
  }
  return out;
}

MpereResult mpere(const Points3& predicted, const Points3& truth, const Faces3& faces) {
  const std::vector<double> per_face = perFaceEdgeError(predicted, truth, faces);
  MpereResult r;
  double sum = 0;
  for (Eigen::Index f = 0; f < faces.rows(); ++f) {
    const double e = per_face[static_cast<std::size_t>(f)];
    if (std::isnan(e)) {
      ++r.faces_skipped;
      for (int k = 0; k < 3; ++k) {
        const int a = faces(f, k), b = faces(f, (k + 1) % 3);
        if ((truth.row(a) - truth.row(b)).norm() == 0.0)
          r.zero_length_edges.insert(r.zero_length_edges.end(), {a, b});
      }
    } else {
      sum += e;
      ++r.faces_measured;
    }
  }
  r.value = r.faces_measured > 0 ? sum / r.faces_measured : 0.0;
  return r;
}

}  // namespace hmr
