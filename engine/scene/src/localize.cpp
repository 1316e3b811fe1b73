#include "hmr/scene/localize.h"

#include <fmt/format.h>
#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/search/kdtree.h>
#include <pcl/segmentation/extract_clusters.h>

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <numbers>
#include <optional>
#include <random>
#include <unordered_map>

#include "hmr/core/error.h"
#include "hmr/core/random.h"
#include "hmr/io/json_file.h"

namespace hmr {
namespace {

using Clock = std::chrono::steady_clock;
double msSince(Clock::time_point t) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  return *mid;
}

// Least-squares plane z = a x + b y + c through `pts`; false when they do not span a plane.
bool fitPlane(const std::vector<Eigen::Vector3d>& pts, Eigen::Vector3d& plane) {
  if (pts.size() < 5) return false;
  Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
  Eigen::Vector3d atb = Eigen::Vector3d::Zero();
  for (const auto& p : pts) {
    const Eigen::Vector3d row(p.x(), p.y(), 1);
    ata += row * row.transpose();
    atb += row * p.z();
  }
  const Eigen::LDLT<Eigen::Matrix3d> ldlt(ata);
  // Degenerate footprints (a line of points) leave the slope undetermined.
  const double n = static_cast<double>(pts.size());
  const Eigen::Matrix2d cov =
      ata.topLeftCorner<2, 2>() / n - (ata.block<2, 1>(0, 2) / n) * (ata.block<1, 2>(2, 0) / n);
  if (cov.determinant() < 0.01 * 0.01 || ldlt.info() != Eigen::Success) return false;
  plane = ldlt.solve(atb);
  return plane.allFinite();
}

// Oriented box (yaw from the xy principal axis) of the points, bottom extended to the ground.
PersonCandidate candidateFrom(const PointCloud& cloud, const GroundModel& ground,
                              std::vector<int> indices) {
  PersonCandidate c;
  c.indices = std::move(indices);
  if (c.indices.empty()) return c;
  Eigen::Vector2d mean = Eigen::Vector2d::Zero();
  for (const int i : c.indices)
    mean += cloud.points[static_cast<std::size_t>(i)].head<2>().cast<double>();
  mean /= static_cast<double>(c.indices.size());
  Eigen::Matrix2d cov = Eigen::Matrix2d::Zero();
  for (const int i : c.indices) {
    const Eigen::Vector2d d =
        cloud.points[static_cast<std::size_t>(i)].head<2>().cast<double>() - mean;
    cov += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(cov);
  const Eigen::Vector2d major = eig.eigenvectors().col(1);
  c.box.yaw = std::atan2(major.y(), major.x());
  const Eigen::Vector2d minor(-major.y(), major.x());
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = Eigen::Vector3d::Constant(-1e30);
  for (const int i : c.indices) {
    const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(i)];
    const Eigen::Vector2d d = p.head<2>().cast<double>() - mean;
    const Eigen::Vector3d local(d.dot(major), d.dot(minor), p.z());
    lo = lo.cwiseMin(local);
    hi = hi.cwiseMax(local);
  }
  const Eigen::Vector2d mid_local = 0.5 * (lo.head<2>() + hi.head<2>());
  const Eigen::Vector2d centre = mean + mid_local.x() * major + mid_local.y() * minor;
  c.ground_z = ground.height(centre.x(), centre.y());
  const double bottom = std::min(lo.z(), c.ground_z);
  c.box.center = Eigen::Vector3d(centre.x(), centre.y(), 0.5 * (bottom + hi.z()));
  c.box.size = Eigen::Vector3d(hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - bottom);
  c.distance = centre.norm();
  return c;
}

struct Shape {
  double top = 0, bottom = 0, length = 0, width = 0;
  double top_elevation = 0;  // elevation angle of the highest point seen from the sensor
  double top_extent = 0;     // horizontal extent of the points in the top 0.15 m
};

double elevation(const Eigen::Vector3f& p) {
  return std::atan2(p.z(), p.head<2>().norm());
}

Shape shapeOf(const PointCloud& cloud, const PersonCandidate& c) {
  Shape s;
  double zmin = 1e30, zmax = -1e30;
  for (const int i : c.indices) {
    zmin = std::min<double>(zmin, cloud.points[static_cast<std::size_t>(i)].z());
    zmax = std::max<double>(zmax, cloud.points[static_cast<std::size_t>(i)].z());
  }
  s.top_elevation = -1e9;
  for (const int i : c.indices)
    s.top_elevation =
        std::max(s.top_elevation, elevation(cloud.points[static_cast<std::size_t>(i)]));
  Eigen::Vector2d lo(1e30, 1e30), hi(-1e30, -1e30);
  const Eigen::Vector2d major(std::cos(c.box.yaw), std::sin(c.box.yaw));
  for (const int i : c.indices) {
    const Eigen::Vector3f& p = cloud.points[static_cast<std::size_t>(i)];
    if (p.z() < zmax - 0.15) continue;
    const Eigen::Vector2d q(p.head<2>().cast<double>().dot(major),
                            p.head<2>().cast<double>().dot(Eigen::Vector2d(-major.y(), major.x())));
    lo = lo.cwiseMin(q);
    hi = hi.cwiseMax(q);
  }
  s.top_extent = (hi - lo).maxCoeff();
  s.top = zmax - c.ground_z;
  s.bottom = zmin - c.ground_z;
  s.length = c.box.size.x();
  s.width = c.box.size.y();
  return s;
}

// A candidate cut across its long axis (the box's yaw) at the emptiest 10 cm between 30% and
// 70% of its length (the fewest points within 5 cm of the cut; the middle on ties); none when
// that place holds more than kSplitDensity of the cluster's mean points per 10 cm, or a half
// would have fewer than 8 points.
constexpr double kSplitDensity = 0.6;
std::optional<std::pair<PersonCandidate, PersonCandidate>> splitAcross(const PointCloud& cloud,
                                                                       const GroundModel& ground,
                                                                       const PersonCandidate& c) {
  const Eigen::Vector2d major(std::cos(c.box.yaw), std::sin(c.box.yaw));
  std::vector<double> along;
  along.reserve(c.indices.size());
  for (const int i : c.indices)
    along.push_back(cloud.points[static_cast<std::size_t>(i)].head<2>().cast<double>().dot(major));
  const auto [lo_it, hi_it] = std::minmax_element(along.begin(), along.end());
  const double lo = *lo_it, length = *hi_it - *lo_it;
  double best_f = 0.5;
  std::size_t best = std::numeric_limits<std::size_t>::max();
  for (int step = 0; step <= 20; ++step) {
    const double f = 0.3 + 0.02 * step, cut = lo + f * length;
    const auto near = static_cast<std::size_t>(std::count_if(
        along.begin(), along.end(), [&](double a) { return std::abs(a - cut) < 0.05; }));
    if (near < best || (near == best && std::abs(f - 0.5) < std::abs(best_f - 0.5))) {
      best = near;
      best_f = f;
    }
  }
  // Two people leave a gap, or a thin place, between them; an object as long (a hedge, a
  // wall) is as dense there as elsewhere.
  const double mean_near = static_cast<double>(along.size()) * 0.1 / std::max(length, 0.1);
  if (static_cast<double>(best) > kSplitDensity * mean_near) return std::nullopt;
  const double best_cut = lo + best_f * length;
  std::vector<int> a, b;
  for (std::size_t k = 0; k < along.size(); ++k)
    (along[k] < best_cut ? a : b).push_back(c.indices[k]);
  if (a.size() < 8 || b.size() < 8) return std::nullopt;
  return std::make_pair(candidateFrom(cloud, ground, a), candidateFrom(cloud, ground, b));
}

// `fov_top` is the frame's highest beam elevation: an object cut off there (a pole, a wall)
// shows only part of its height.
bool looksLikePerson(const Shape& s, const LocalizeOptions& o, double fov_top) {
  // Cut off by the top of the field of view: a close tall person (head above the sensor), a
  // pole or a wall; kept when the footprint is as wide as a person's shoulders and the cut
  // top as narrow as a head.
  if (o.reject_fov_truncated &&
      s.top_elevation > fov_top - o.fov_margin_deg * std::numbers::pi / 180 &&
      (s.length < o.truncated_min_length_m || s.top_extent > o.truncated_max_top_m))
    return false;
  return s.width >= std::max(o.min_width_m, o.min_flatness * s.length) && s.top >= o.min_top_m &&
         s.top <= o.max_top_m && s.bottom <= o.max_bottom_m && s.top - s.bottom >= o.min_extent_m &&
         s.length <= o.max_length_m && s.width <= o.max_width_m;
}

// Euclidean clusters (PCL) of the given points. Points are first binned into voxels (tolerance /
// 2.5 wide) and the voxel centroids clustered: dense near-field objects then cost no
// more than sparse far ones. `min_points` counts the original points.
std::vector<std::vector<int>> euclideanClusters(const PointCloud& cloud,
                                                const std::vector<int>& indices, double tolerance,
                                                int min_points) {
  std::vector<std::vector<int>> out;
  if (indices.empty()) return out;
  const double voxel = tolerance / 2.5;
  std::unordered_map<std::uint64_t, int> voxel_of_key;
  std::vector<int> voxel_of_point(indices.size());
  std::vector<Eigen::Vector3d> sums;
  std::vector<int> counts;
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const auto& p = cloud.points[static_cast<std::size_t>(indices[k])];
    // 21 bits per axis: +-100 km at any tolerance used here.
    auto cell = [&](float v) {
      return static_cast<std::uint64_t>(std::floor(v / voxel) + (1 << 20)) & 0x1fffff;
    };
    const std::uint64_t key = cell(p.x()) | cell(p.y()) << 21 | cell(p.z()) << 42;
    const auto [it, fresh] = voxel_of_key.try_emplace(key, static_cast<int>(sums.size()));
    if (fresh) {
      sums.emplace_back(Eigen::Vector3d::Zero());
      counts.push_back(0);
    }
    voxel_of_point[k] = it->second;
    sums[static_cast<std::size_t>(it->second)] += p.cast<double>();
    ++counts[static_cast<std::size_t>(it->second)];
  }
  auto pc = std::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  pc->reserve(sums.size());
  for (std::size_t v = 0; v < sums.size(); ++v) {
    const Eigen::Vector3d c = sums[v] / counts[v];
    pc->push_back(pcl::PointXYZ(static_cast<float>(c.x()), static_cast<float>(c.y()),
                                static_cast<float>(c.z())));
  }
  auto tree = std::make_shared<pcl::search::KdTree<pcl::PointXYZ>>();
  tree->setInputCloud(pc);
  pcl::EuclideanClusterExtraction<pcl::PointXYZ> ec;
  ec.setClusterTolerance(tolerance);
  ec.setMinClusterSize(1);
  ec.setMaxClusterSize(std::numeric_limits<int>::max());
  ec.setSearchMethod(tree);
  ec.setInputCloud(pc);
  std::vector<pcl::PointIndices> clusters;
  ec.extract(clusters);
  std::vector<int> cluster_of_voxel(sums.size(), -1);
  for (std::size_t c = 0; c < clusters.size(); ++c) {
    for (const int v : clusters[c].indices)
      cluster_of_voxel[static_cast<std::size_t>(v)] = static_cast<int>(c);
  }
  std::vector<std::vector<int>> members(clusters.size());
  for (std::size_t k = 0; k < indices.size(); ++k) {
    const int c = cluster_of_voxel[static_cast<std::size_t>(voxel_of_point[k])];
    if (c >= 0) members[static_cast<std::size_t>(c)].push_back(indices[k]);
  }
  for (auto& m : members) {
    if (static_cast<int>(m.size()) >= min_points) out.push_back(std::move(m));
  }
  return out;
}

// A cheap first test for box membership: the circle around the box's footprint.
struct FootprintCircle {
  FootprintCircle(const Box3& box, double margin)
      : centre(box.center.head<2>().cast<float>()),
        radius2(static_cast<float>(std::pow(0.5 * box.size.head<2>().norm() + margin * 1.5, 2))) {}
  bool mayContain(const Eigen::Vector3f& p) const {
    return (p.head<2>() - centre).squaredNorm() <= radius2;
  }
  Eigen::Vector2f centre;
  float radius2;
};

double nearestGap(const PointCloud& cloud, const PersonCandidate& a, const PersonCandidate& b) {
  double best = 1e30;
  for (const int i : a.indices) {
    for (const int j : b.indices) {
      best = std::min<double>(best, (cloud.points[static_cast<std::size_t>(i)] -
                                     cloud.points[static_cast<std::size_t>(j)])
                                        .squaredNorm());
    }
  }
  return std::sqrt(best);
}

}  // namespace

std::string LocalizeOptions::Check() const {
  return OptionCheck()
      .require(ground_cell_m >= 0.5 && ground_cell_m <= 20, "ground_cell_m", "lie in [0.5, 20]",
               ground_cell_m)
      .require(ground_band_m >= 0 && ground_band_m <= 2, "ground_band_m", "lie in [0, 2]",
               ground_band_m)
      .require(cluster_tolerance_m > 0.05 && cluster_tolerance_m < 2, "cluster_tolerance_m",
               "lie in (0.05, 2)", cluster_tolerance_m)
      .require(min_cluster_points >= 1, "min_cluster_points", "be >= 1", min_cluster_points)
      .require(max_range_m > 1 && max_range_m <= 500, "max_range_m", "lie in (1, 500]", max_range_m)
      .require(merge_gap_m >= 0 && merge_gap_m <= 2, "merge_gap_m", "lie in [0, 2]", merge_gap_m)
      .require(min_top_m >= 0, "min_top_m", "be >= 0", min_top_m)
      .require(max_top_m >= min_top_m, "max_top_m", fmt::format("be >= min_top_m = {}", min_top_m),
               max_top_m)
      .require(max_bottom_m >= 0, "max_bottom_m", "be >= 0", max_bottom_m)
      .require(min_extent_m >= 0, "min_extent_m", "be >= 0", min_extent_m)
      .require(max_length_m > 0, "max_length_m", "be > 0", max_length_m)
      .require(max_width_m > 0, "max_width_m", "be > 0", max_width_m)
      .require(min_width_m >= 0, "min_width_m", "be >= 0", min_width_m)
      .require(min_flatness >= 0 && min_flatness <= 1, "min_flatness", "lie in [0, 1]",
               min_flatness)
      .require(fov_margin_deg >= 0 && fov_margin_deg <= 10, "fov_margin_deg", "lie in [0, 10]",
               fov_margin_deg)
      .require(truncated_min_length_m >= 0, "truncated_min_length_m", "be >= 0",
               truncated_min_length_m)
      .require(truncated_max_top_m >= 0, "truncated_max_top_m", "be >= 0", truncated_max_top_m)
      .require(crop_margin_m >= 0 && crop_margin_m <= 2, "crop_margin_m", "lie in [0, 2]",
               crop_margin_m)
      .require(std::isfinite(foot_height_m), "foot_height_m", "be finite", foot_height_m)
      .problem();
}

const JsonFields<LocalizeOptions>& localizeOptionsFields() {
  using L = LocalizeOptions;
  static const JsonFields<L> fields = JsonFields<L>()
                                          .add("ground_cell_m", &L::ground_cell_m)
                                          .add("ground_band_m", &L::ground_band_m)
                                          .add("cluster_tolerance_m", &L::cluster_tolerance_m)
                                          .add("min_cluster_points", &L::min_cluster_points)
                                          .add("max_range_m", &L::max_range_m)
                                          .add("merge_gap_m", &L::merge_gap_m)
                                          .add("split_pairs", &L::split_pairs)
                                          .add("min_top_m", &L::min_top_m)
                                          .add("max_top_m", &L::max_top_m)
                                          .add("max_bottom_m", &L::max_bottom_m)
                                          .add("min_extent_m", &L::min_extent_m)
                                          .add("max_length_m", &L::max_length_m)
                                          .add("max_width_m", &L::max_width_m)
                                          .add("min_width_m", &L::min_width_m)
                                          .add("min_flatness", &L::min_flatness)
                                          .add("reject_fov_truncated", &L::reject_fov_truncated)
                                          .add("fov_margin_deg", &L::fov_margin_deg)
                                          .add("truncated_min_length_m", &L::truncated_min_length_m)
                                          .add("truncated_max_top_m", &L::truncated_max_top_m)
                                          .add("crop_margin_m", &L::crop_margin_m)
                                          .add("cube_crop", &L::cube_crop)
                                          .add("foot_height_m", &L::foot_height_m);
  return fields;
}

nlohmann::json toJson(const LocalizeOptions& options) {
  nlohmann::json j;
  localizeOptionsFields().write(options, j);
  return j;
}

LocalizeOptions localizeOptionsFromJson(const nlohmann::json& json, const std::string& what) {
  return readOptionsJson(localizeOptionsFields(), json, what);
}

GroundModel GroundModel::fit(const PointCloud& cloud, const LocalizeOptions& options) {
  GroundModel g;
  g.cell_ = options.ground_cell_m;
  const double r = options.max_range_m;
  g.x0_ = -r;
  g.y0_ = -r;
  g.nx_ = g.ny_ = static_cast<int>(std::ceil(2 * r / g.cell_));
  const std::size_t cells = static_cast<std::size_t>(g.nx_) * static_cast<std::size_t>(g.ny_);
  std::vector<std::vector<Eigen::Vector3d>> in_cell(cells);
  for (const auto& p : cloud.points) {
    const int cx = static_cast<int>(std::floor((p.x() - g.x0_) / g.cell_));
    const int cy = static_cast<int>(std::floor((p.y() - g.y0_) / g.cell_));
    if (cx < 0 || cy < 0 || cx >= g.nx_ || cy >= g.ny_) continue;
    in_cell[static_cast<std::size_t>(cy) * static_cast<std::size_t>(g.nx_) +
            static_cast<std::size_t>(cx)]
        .push_back(p.cast<double>());
  }
  std::vector<double> centre_height(cells, std::numeric_limits<double>::quiet_NaN());
  g.planes_.assign(cells, Eigen::Vector3d::Zero());
  std::vector<double> all;
  for (std::size_t k = 0; k < cells; ++k) {
    auto& pts = in_cell[k];
    if (pts.size() < 3) continue;
    std::vector<double> z;
    z.reserve(pts.size());
    for (const auto& p : pts) z.push_back(p.z());
    std::sort(z.begin(), z.end());
    const double low = z[pts.size() / 50];  // robust minimum (range-noise outliers below)
    std::vector<Eigen::Vector3d> seeds;
    for (const auto& p : pts) {
      if (p.z() < low + 0.15) seeds.push_back(p);
    }
    std::vector<double> seed_z;
    for (const auto& p : seeds) seed_z.push_back(p.z());
    Eigen::Vector3d plane(0, 0, median(seed_z));
    // Refit twice to the points near the plane: slopes bring back the high side's ground,
    // objects standing on it drop out.
    Eigen::Vector3d fitted;
    bool ok = fitPlane(seeds, fitted);
    for (int iter = 0; ok && iter < 2; ++iter) {
      std::vector<Eigen::Vector3d> inliers;
      for (const auto& p : pts) {
        if (std::abs(p.z() - fitted.dot(Eigen::Vector3d(p.x(), p.y(), 1))) < 0.08)
          inliers.push_back(p);
      }
      Eigen::Vector3d refit;
      if (fitPlane(inliers, refit)) fitted = refit;
    }
    if (ok && fitted.head<2>().norm() < 0.35) plane = fitted;
    g.planes_[k] = plane;
    const double cx =
        g.x0_ + (static_cast<double>(k % static_cast<std::size_t>(g.nx_)) + 0.5) * g.cell_;
    const double cy =
        g.y0_ + (static_cast<double>(k / static_cast<std::size_t>(g.nx_)) + 0.5) * g.cell_;
    centre_height[k] = plane.dot(Eigen::Vector3d(cx, cy, 1));
    all.push_back(centre_height[k]);
  }
  g.fallback_ = median(all);
  // Regions far above their neighbours saw only objects (a car roof, a person's legs): they
  // take the neighbours' median; empty regions take it too.
  const std::vector<double> before = centre_height;
  for (std::size_t k = 0; k < cells; ++k) {
    const int cx = static_cast<int>(k % static_cast<std::size_t>(g.nx_)),
              cy = static_cast<int>(k / static_cast<std::size_t>(g.nx_));
    std::vector<double> around;
    for (int ring = 1; ring <= 3 && around.size() < 3; ++ring) {
      for (int dy = -ring; dy <= ring; ++dy) {
        for (int dx = -ring; dx <= ring; ++dx) {
          if (std::max(std::abs(dx), std::abs(dy)) != ring) continue;
          const int x = cx + dx, y = cy + dy;
          if (x < 0 || y < 0 || x >= g.nx_ || y >= g.ny_) continue;
          const double h = before[static_cast<std::size_t>(y) * static_cast<std::size_t>(g.nx_) +
                                  static_cast<std::size_t>(x)];
          if (std::isfinite(h)) around.push_back(h);
        }
      }
    }
    const double m = around.empty() ? g.fallback_ : median(around);
    if (!std::isfinite(before[k]) || before[k] > m + 0.25) g.planes_[k] = Eigen::Vector3d(0, 0, m);
  }
  return g;
}

double GroundModel::height(double x, double y) const {
  const int cx = static_cast<int>(std::floor((x - x0_) / cell_));
  const int cy = static_cast<int>(std::floor((y - y0_) / cell_));
  if (cx < 0 || cy < 0 || cx >= nx_ || cy >= ny_) return fallback_;
  return planes_[static_cast<std::size_t>(cy) * static_cast<std::size_t>(nx_) +
                 static_cast<std::size_t>(cx)]
      .dot(Eigen::Vector3d(x, y, 1));
}

Localization removeGround(const PointCloud& cloud, const LocalizeOptions& options) {
  requireValid(options.Check(), "localize options");
  const auto start = Clock::now();
  Localization out;
  out.ground = GroundModel::fit(cloud, options);
  out.is_ground.resize(cloud.size(), 0);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (out.ground.above(cloud.points[i]) < options.ground_band_m) {
      out.is_ground[i] = 1;
      ++out.stats.ground_points;
    }
  }
  out.stats.ground_ms = msSince(start);
  out.stats.total_ms = out.stats.ground_ms;
  return out;
}

Localization localizePersons(const PointCloud& cloud, const LocalizeOptions& options) {
  const auto start = Clock::now();
  Localization out = removeGround(cloud, options);
  const auto cluster_start = Clock::now();
  std::vector<int> candidates;
  const double r2 = options.max_range_m * options.max_range_m;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const auto& p = cloud.points[i];
    // Nothing a person is made of lies more than 3 m above the ground; cutting there also
    // keeps tall things (poles, walls) tall enough to be refused.
    if (!out.is_ground[i] && p.head<2>().squaredNorm() < r2 && out.ground.above(p) < 3.0)
      candidates.push_back(static_cast<int>(i));
  }
  const auto clusters =
      euclideanClusters(cloud, candidates, options.cluster_tolerance_m, options.min_cluster_points);
  out.stats.clusters = static_cast<int>(clusters.size());
  // The top of the field of view: a high quantile of the elevations (robust to stray returns).
  double fov_top = 0;
  if (!cloud.points.empty()) {
    std::vector<double> el;
    el.reserve(cloud.size());
    for (const auto& p : cloud.points) el.push_back(elevation(p));
    const auto q = el.begin() + static_cast<std::ptrdiff_t>(el.size() - 1 - el.size() / 20000);
    std::nth_element(el.begin(), q, el.end());
    fov_top = *q;
  }
  std::vector<PersonCandidate> parts;
  std::vector<Shape> shapes;
  for (const auto& c : clusters) {
    parts.push_back(candidateFrom(cloud, out.ground, c));
    shapes.push_back(shapeOf(cloud, parts.back()));
  }
  // Merge split persons: nearby clusters whose union still has a person's shape.
  for (bool merged = true; merged;) {
    merged = false;
    for (std::size_t a = 0; a < parts.size() && !merged; ++a) {
      for (std::size_t b = a + 1; b < parts.size() && !merged; ++b) {
        // Parts too big for a person already cannot be half of one.
        auto tooBig = [&](const Shape& x) {
          return x.length > options.max_length_m || x.width > options.max_width_m ||
                 x.top > options.max_top_m;
        };
        if (tooBig(shapes[a]) || tooBig(shapes[b])) continue;
        const double centre_gap = (parts[a].box.center - parts[b].box.center).head<2>().norm();
        if (centre_gap > options.max_length_m) continue;
        const bool fragment = !looksLikePerson(shapes[a], options, fov_top) ||
                              !looksLikePerson(shapes[b], options, fov_top);
        if (!(centre_gap < 0.5 ||
              (fragment && nearestGap(cloud, parts[a], parts[b]) < 2 * options.merge_gap_m)))
          continue;
        std::vector<int> joined = parts[a].indices;
        joined.insert(joined.end(), parts[b].indices.begin(), parts[b].indices.end());
        PersonCandidate u = candidateFrom(cloud, out.ground, joined);
        const Shape su = shapeOf(cloud, u);
        if (!looksLikePerson(su, options, fov_top)) continue;
        parts[a] = std::move(u);
        shapes[a] = su;
        parts.erase(parts.begin() + static_cast<std::ptrdiff_t>(b));
        shapes.erase(shapes.begin() + static_cast<std::ptrdiff_t>(b));
        ++out.stats.merged;
        merged = true;
      }
    }
  }
  for (const PersonCandidate& c : parts) out.clusters.push_back(c.indices);
  const std::size_t clustered = parts.size();
  for (std::size_t k = 0; options.split_pairs && k < clustered; ++k) {
    if (looksLikePerson(shapes[k], options, fov_top)) continue;
    const Shape& s = shapes[k];
    if (s.length <= options.max_length_m || s.length > 2 * options.max_length_m ||
        s.top < options.min_top_m || s.top > options.max_top_m)
      continue;
    std::optional<std::pair<PersonCandidate, PersonCandidate>> halves =
        splitAcross(cloud, out.ground, parts[k]);
    if (!halves) continue;
    const Shape sa = shapeOf(cloud, halves->first), sb = shapeOf(cloud, halves->second);
    if (!looksLikePerson(sa, options, fov_top) || !looksLikePerson(sb, options, fov_top)) continue;
    parts[k] = std::move(halves->first);
    shapes[k] = sa;
    parts.push_back(std::move(halves->second));
    shapes.push_back(sb);
    ++out.stats.split;
  }
  for (std::size_t k = 0; k < parts.size(); ++k) {
    if (looksLikePerson(shapes[k], options, fov_top)) out.persons.push_back(std::move(parts[k]));
  }
  std::sort(out.persons.begin(), out.persons.end(),
            [](const auto& a, const auto& b) { return a.distance < b.distance; });
  out.stats.cluster_ms = msSince(cluster_start);
  out.stats.total_ms = msSince(start);
  return out;
}

PersonCandidate personInBox(const PointCloud& cloud, const Localization& ground, const Box3& box,
                            const LocalizeOptions& options) {
  std::vector<int> inside;
  const FootprintCircle near(box, options.crop_margin_m);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (!ground.is_ground[i] && near.mayContain(cloud.points[i]) &&
        box.contains(cloud.points[i].cast<double>(), options.crop_margin_m))
      inside.push_back(static_cast<int>(i));
  }
  PersonCandidate c = candidateFrom(cloud, ground.ground, inside);
  c.box = box;
  c.distance = box.center.head<2>().norm();
  c.ground_z = ground.ground.height(box.center.x(), box.center.y());
  return c;
}

PersonCandidate personAtSeed(const PointCloud& cloud, const Localization& ground,
                             const Eigen::Vector3d& seed, const LocalizeOptions& options) {
  std::vector<int> near;
  int nearest = -1;
  double best = 1e30;
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    if (ground.is_ground[i]) continue;
    const Eigen::Vector3d p = cloud.points[i].cast<double>();
    const double d = (p - seed).head<2>().norm();
    if (d > 1.0 || ground.ground.above(cloud.points[i]) > 3.0) continue;
    near.push_back(static_cast<int>(i));
    if ((p - seed).norm() < best) {
      best = (p - seed).norm();
      nearest = static_cast<int>(i);
    }
  }
  if (nearest < 0)
    throw InputError(
        fmt::format("no points above the ground within 1 m of the seed ({:.2f}, {:.2f}, {:.2f})",
                    seed.x(), seed.y(), seed.z()));
  for (auto& c : euclideanClusters(cloud, near, options.cluster_tolerance_m, 1)) {
    if (std::find(c.begin(), c.end(), nearest) != c.end())
      return candidateFrom(cloud, ground.ground, c);
  }
  return candidateFrom(cloud, ground.ground, {nearest});
}

Crop makeCrop(const PointCloud& cloud, const Localization& ground, const PersonCandidate& person,
              const LocalizeOptions& options) {
  Box3 region = person.box;
  double margin = options.crop_margin_m;
  if (options.cube_crop) {
    region.size = Eigen::Vector3d::Constant(2.0);
    region.center.z() = person.ground_z + 1.0;
    margin = 0;
  }
  Crop crop;
  crop.cloud.origin = cloud.origin;
  crop.box = person.box;
  crop.distance = person.distance;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(1e30f), hi = Eigen::Vector3f::Constant(-1e30f);
  const FootprintCircle near(region, margin);
  for (std::size_t i = 0; i < cloud.size(); ++i) {
    const Eigen::Vector3f& p = cloud.points[i];
    if (!near.mayContain(p) || !region.contains(p.cast<double>(), margin)) continue;
    if (ground.ground.above(p) < options.foot_height_m) continue;
    crop.cloud.points.push_back(p);
    if (!cloud.intensity.empty()) crop.cloud.intensity.push_back(cloud.intensity[i]);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (!crop.cloud.empty()) crop.centre = 0.5f * (lo + hi);
  return crop;
}

std::vector<Eigen::Vector3f> resamplePoints(const std::vector<Eigen::Vector3f>& points,
                                            std::size_t count, std::uint64_t seed, bool pad) {
  if (points.empty()) return {};
  std::mt19937_64 rng(seed);
  std::vector<std::size_t> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  deterministicShuffle(order.begin(), order.end(), rng);
  std::vector<Eigen::Vector3f> out;
  const std::size_t keep = std::min(count, points.size());
  std::sort(order.begin(), order.begin() + static_cast<std::ptrdiff_t>(keep));
  for (std::size_t i = 0; i < keep; ++i) out.push_back(points[order[i]]);
  while (pad && out.size() < count) out.push_back(points[rng() % points.size()]);
  return out;
}

}  // namespace hmr
