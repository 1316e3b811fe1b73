#pragma once
// The learned LiDAR-HMR engine: PRN (point transformer, votes, refinement) -> MRN (coarse-to-fine
// mesh over the body model's vertex hierarchy) -> MeshIK (body parameters, re-posed mesh).
//
// Input: one person crop (hmr::PointCloud, points in the sensor frame, relative to the cloud's
// origin). Outputs are in the same frame as crop.points. The network works in the crop's own frame:
// centred on its bounding-box centre, turned about the vertical so that the sensor lies along -x,
// and resampled to NetConfig::num_points (random subset, or every point plus duplicates). Weights
// files record the body model's hash (bodyModelHash); loading them with another body model throws
// hmr::InputError saying so. libtorch stays behind the pimpl.
#include <array>
#include <filesystem>
#include <memory>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/io/point_cloud.h"
#include "hmr/net/net_config.h"

namespace hmr {

struct NetTimings {
  double prepare_ms = 0;  // centring, resampling, tensors
  double prn_ms = 0;
  double mrn_ms = 0;
  double mesh_ik_ms = 0;
  double total_ms = 0;
};

struct NetResult {
  Eigen::Matrix<double, kNetJoints, 3, Eigen::RowMajor> prn_joints;  // refined, kEvalJoints order
  Eigen::Matrix<double, kNetJoints, 3, Eigen::RowMajor> voted_joints;
  std::array<bool, kNetJoints> voted{};  // false: no point voted, refinement filled it
  JointPositions joints;                 // the 24 joints of the MeshIK body
  std::vector<Points3> levels;           // MRN mesh per hierarchy level (0: full mesh)
  BodyParams params;                     // MeshIK, in the crop's frame
  Points3 vertices;                      // the body model's mesh for `params`
  // The body before the polish's pose prior (NetConfig::ik_pose_weight; the same body without
  // it), where the second polish starts.
  BodyParams free_params;
  JointPositions free_joints;
  std::vector<float> person_confidence;  // per input point: 1 - p(background)
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  NetTimings timings;
};

class LidarHmrNet {
 public:
  // Fresh weights drawn from `seed` (torch's initialisers).
  LidarHmrNet(std::shared_ptr<const BodyModel> model, NetConfig config = {},
              std::uint64_t seed = 1);
  // Reads a weights file (written by save() or hmr train). Throws hmr::InputError for a file
  // that is not one, or that was made for another body model.
  static LidarHmrNet load(const std::filesystem::path& path,
                          std::shared_ptr<const BodyModel> model);
  LidarHmrNet(LidarHmrNet&&) noexcept;
  LidarHmrNet& operator=(LidarHmrNet&&) noexcept;
  ~LidarHmrNet();

  void save(const std::filesystem::path& path) const;  // atomically
  // Throws hmr::InputError for an empty crop (or one without a finite point).
  NetResult infer(const PointCloud& crop) const;
  std::vector<NetResult> infer(const std::vector<PointCloud>& crops) const;  // one batch

  // The network's differentiable MeshIK layer on one mesh with the model's topology, in double
  // precision (what infer() runs on the MRN mesh). Throws hmr::InputError for another vertex
  // count.
  struct IkResult {
    BodyParams params;
    Points3 vertices;
    JointPositions joints;
  };
  IkResult meshIk(const Points3& mesh) const;

  // libtorch's intra-op threads for every network of the process (the default: one per core).
  static void setThreads(int threads);
  // The file that libtorch's sgemm_ resolves to in this process (the link order decides: see
  // engine/CMakeLists.txt), with its real path when that is a link, e.g. "/lib/.../libblas.so.3
  // (/usr/lib/.../openblas-openmp/libblas.so.3)". Benchmarks and `hmr train` print it.
  static std::string blasLibrary();

  const NetConfig& config() const;
  const BodyModel& model() const;
  std::int64_t numParameters() const;
  // Multiply-adds x 2 per person at batch 1 in infer(), counted layer by layer (kNN, attention,
  // MLPs, graph convolutions, MeshIK; the flip test's second PRN pass, not the polish); a
  // breakdown by stage.
  struct Flops {
    double prn = 0, mrn = 0, mesh_ik = 0;
    double total() const { return prn + mrn + mesh_ik; }
  };
  Flops flopsPerPerson() const;

  struct Impl;  // engine/net/src
  Impl& impl() const { return *impl_; }

 private:
  explicit LidarHmrNet(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace hmr
