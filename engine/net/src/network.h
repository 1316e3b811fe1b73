#pragma once
// The LiDAR-HMR network in libtorch (private to engine/net; included by network.cpp,
// lidar_hmr.cpp and trainer.cpp only, the three translation units that pay for torch.h).
#include <torch/torch.h>

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "hmr/body/body_model.h"
#include "hmr/net/net_config.h"

namespace hmr::net {

// Body-model constants as tensors (double; cast to the input's dtype where used).
struct BodyTensors {
  int num_vertices = 0, num_betas = 0;
  torch::Tensor v_template;   // V x 3
  torch::Tensor shapedirs;    // V x 3 x B
  torch::Tensor posedirs;     // V x 3 x 207 or undefined
  torch::Tensor j_regressor;  // 24 x V (dense)
  torch::Tensor weights;      // V x 24 (dense)
  torch::Tensor faces;        // F x 3 (long)
  std::vector<int> parents;
  // MeshIK: per joint the vertex set and its V x 24 weight rows.
  std::vector<torch::Tensor> ik_sets, ik_weights;  // long (n_k), double (n_k x 24)
  torch::Tensor shape_rows;                        // vertices used by the shape solve (every 16th)
  struct Level {
    int num_vertices = 0;
    torch::Tensor parent;       // long, per vertex of the next finer level (level > 0)
    torch::Tensor child_slot;   // long, 0 or 1, per vertex of the next finer level
    torch::Tensor child_count;  // double, per vertex of this level
    torch::Tensor adjacency;    // sparse, row-normalised (I + A), float
    torch::Tensor edges;        // long E x 2
    torch::Tensor faces;        // long F x 3
  };
  std::vector<Level> levels;  // 0: full mesh
};
BodyTensors makeBodyTensors(const BodyModel& model);

// The frame the network works in, for training and inference alike: centred on the crop's
// bounding-box centre and turned about the vertical so that the sensor lies along -x (every
// person is seen as if straight ahead of the sensor; its azimuth around the sensor no longer
// varies what the network sees). p_net = rotation * (p - centre).
struct CropFrame {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
  Eigen::Vector3f toNet(const Eigen::Vector3f& p) const {
    return (rotation * (p.cast<double>() - centre)).cast<float>();
  }
  Eigen::Vector3d toNet(const Eigen::Vector3d& p) const { return rotation * (p - centre); }
  Eigen::RowVector3d fromNet(const Eigen::RowVector3d& q) const {
    return (rotation.transpose() * q.transpose() + centre).transpose();
  }
};
// From the points (their bounding box; `finite` lists the ones to use, empty: all).
CropFrame cropFrame(const std::vector<Eigen::Vector3f>& points,
                    const std::vector<int>& finite = {});

// Ground-truth mesh at every level (recursive mean of children), from B x V x 3.
std::vector<torch::Tensor> coarsenLevels(const BodyTensors& body, const torch::Tensor& level0);

// Pre-norm multi-head self-attention + feed-forward over B x S x D.
struct AttentionBlockImpl : torch::nn::Module {
  AttentionBlockImpl(int dim, int heads);
  torch::Tensor forward(const torch::Tensor& x);
  int dim_, heads_;
  torch::nn::LayerNorm n1{nullptr}, n2{nullptr};
  torch::nn::Linear qkv{nullptr}, proj{nullptr}, ff1{nullptr}, ff2{nullptr};
};
TORCH_MODULE(AttentionBlock);

// Point Transformer v2 grouped vector attention over k neighbours, with a feed-forward.
struct GvaBlockImpl : torch::nn::Module {
  // `scale`: the neighbour spacing of its level (metres); relative positions are divided by it
  // so that the position encoding sees values near 1 (PTv2 normalises them with BatchNorm).
  GvaBlockImpl(int channels, int groups, double scale);
  // x: M x C, pos: M x 3, nbr: M x K (indices into the M rows).
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& pos, const torch::Tensor& nbr);
  int c_, g_;
  double scale_;
  torch::nn::LayerNorm n1{nullptr}, n2{nullptr};
  torch::nn::Linear q{nullptr}, k{nullptr}, v{nullptr}, pe1{nullptr}, pe2{nullptr}, w1{nullptr},
      w2{nullptr}, proj{nullptr}, ff1{nullptr}, ff2{nullptr};
};
TORCH_MODULE(GvaBlock);

// Residual graph convolution over B x n x D with a sparse n x n adjacency.
struct GraphConvImpl : torch::nn::Module {
  explicit GraphConvImpl(int dim);
  torch::Tensor forward(const torch::Tensor& x, const torch::Tensor& adjacency);
  torch::nn::LayerNorm norm{nullptr};
  torch::nn::Linear l1{nullptr}, l2{nullptr};
};
TORCH_MODULE(GraphConv);

struct PrnOutput {
  torch::Tensor points;        // B x N x 3, the input
  torch::Tensor features;      // B x N x C0
  torch::Tensor offsets;       // B x N x 3
  torch::Tensor seg_logits;    // B x N x 16 (background last)
  torch::Tensor voted;         // B x 15 x 3 (0 where not voted)
  torch::Tensor voted_mask;    // B x 15 bool
  torch::Tensor joints;        // B x 15 x 3, refined
  torch::Tensor point_tokens;  // B x T x D
};

struct MrnOutput {
  std::vector<torch::Tensor> levels;  // B x n_l x 3, level 0 first
};

struct IkOutput {
  torch::Tensor global;    // B x 24 x 3 x 3
  torch::Tensor local;     // B x 24 x 3 x 3
  torch::Tensor betas;     // B x nb
  torch::Tensor root;      // B x 3, posed root joint
  torch::Tensor vertices;  // B x V x 3
  torch::Tensor joints;    // B x 24 x 3
};

struct IkSettings {
  int pose_sweeps = 1;
  int shape_rounds = 1;
  double shape_ridge = 1e-6;
};
// Weighted orthogonal Procrustes, B x 3 x 3: the rotation R (det +1) maximising tr(R H) for
// H = sum w a b^T, so R maps the rows a onto b; its gradient stays finite when singular values
// repeat (see network.cpp).
torch::Tensor procrustes(const torch::Tensor& h);

// MeshIK as a differentiable layer (solve layer's MeshIk without its Gauss-Newton polish).
IkOutput meshIk(const BodyTensors& body, const torch::Tensor& mesh, const IkSettings& s = {});
inline IkSettings ikSettings(const NetConfig& c) {
  return {c.ik_pose_sweeps, c.ik_shape_rounds, 1e-6};
}
// LBS of the model for global rotations (B x 24 x 3 x 3), betas and the posed root.
IkOutput skin(const BodyTensors& body, const torch::Tensor& global, const torch::Tensor& betas,
              const torch::Tensor& root);

struct LidarHmrModuleImpl : torch::nn::Module {
  LidarHmrModuleImpl(const NetConfig& config, const BodyTensors& body);
  // points: B x N x 3, person-centred.
  PrnOutput prn(const torch::Tensor& points);
  MrnOutput mrn(const PrnOutput& prn);

  NetConfig cfg;
  std::vector<int> level_sizes;
  // PRN
  torch::nn::Linear embed{nullptr};
  std::vector<GvaBlock> enc, dec;
  std::vector<torch::nn::Linear> down, up;
  torch::nn::Sequential offset_head{nullptr}, seg_head{nullptr};
  torch::nn::Linear joint_in{nullptr}, point_in{nullptr};
  torch::Tensor joint_embed;
  std::vector<AttentionBlock> refine;
  torch::nn::Sequential refine_out{nullptr};
  // MRN
  torch::nn::Linear start_tokens{nullptr}, start_pos{nullptr}, mrn_points{nullptr};
  std::vector<AttentionBlock> level_attention;  // per level that has attention (else empty)
  std::vector<int> attention_index;             // level -> index into level_attention or -1
  std::vector<GraphConv> level_gcn;
  std::vector<torch::Tensor> level_embed;  // undefined where a level has none
  torch::nn::Linear child0{nullptr}, child1{nullptr};
  torch::nn::Sequential decoder{nullptr};
  // mesh_head "direct" (the ablation baseline) has this instead of the MRN modules above.
  torch::nn::Sequential direct{nullptr};
  const BodyTensors* body_ = nullptr;
};
TORCH_MODULE(LidarHmrModule);
// The shape head (NetConfig::shape_head): betas B x nb from rotation-invariant summaries of the
// PRN and MRN outputs (pairwise distances of the 15 PRN joints and of the MRN's coarsest level,
// per joint the mean distance of its segmented points from it and their total weight, mean- and
// max-pooled point features, mean point token). Kept apart from LidarHmrModule so
// that weights and checkpoints made without it still load.
struct ShapeHeadImpl : torch::nn::Module {
  ShapeHeadImpl(const NetConfig& config, const BodyTensors& body);
  torch::Tensor forward(const PrnOutput& prn, const MrnOutput& mrn);
  torch::nn::LayerNorm pooled_norm{nullptr};
  torch::nn::Sequential mlp{nullptr};
};
TORCH_MODULE(ShapeHead);

// Whether a parameter name of LidarHmrModule belongs to the mesh head (MRN or direct), not the
// PRN.
bool isMeshHeadParameter(const std::string& name);

// Multiply-add counts x 2 per person at batch 1.
// The weights file's format tag, and the shape head's hidden width and inputs: its pooled
// features (mean and max of the point features, mean point token) and all of its inputs
// (ShapeHead::forward concatenates them in this order).
inline constexpr const char* kWeightsFormat = "hmr-lidar-hmr-weights/1";
inline constexpr int kShapeHidden = 128;
int64_t shapePooled(const NetConfig& c);
int64_t shapeInputs(const NetConfig& c, const BodyTensors& body);

struct FlopCount {
  double prn = 0, mrn = 0, mesh_ik = 0;
};
FlopCount countFlops(const NetConfig& config, const BodyTensors& body);

// Losses; `terms` receives each named term (as double).
struct Targets {
  torch::Tensor points;    // B x N x 3 (centred)
  torch::Tensor joints15;  // B x 15 x 3 (centred)
  torch::Tensor joints24;  // B x 24 x 3
  torch::Tensor vertices;  // B x V x 3
  torch::Tensor betas;     // B x nb
};
// A rank's part of a batch in data-parallel training: each loss (and term) a rank returns is its
// share of the whole batch's, so that the sum over the ranks is the loss one process would
// compute on the whole batch: means over samples are scaled by `fraction` (this rank's samples
// over the batch's), and the denominators of masked means are summed over the ranks by
// `total`. The default is the whole batch in one process (fraction 1, total = identity).
struct BatchShare {
  double fraction = 1;
  std::function<torch::Tensor(const torch::Tensor&)> total;  // sums a count over the ranks
  torch::Tensor mean(const torch::Tensor& x) const;          // x.mean() * fraction
  torch::Tensor ratio(const torch::Tensor& num,
                      const torch::Tensor& den) const;  // num / total(den)
};
torch::Tensor prnLoss(const PrnOutput& out, const Targets& t, std::map<std::string, double>& terms,
                      const BatchShare& share = {});
torch::Tensor meshLoss(const BodyTensors& body, const MrnOutput& mrn, const IkOutput& ik,
                       const Targets& t, std::map<std::string, double>& terms,
                       const BatchShare& share = {});
// Mean rest-pose vertex distance (m) between the shapes of `betas` and `truth` (B x nb each),
// over the shape solve's vertices (BodyTensors::shape_rows): what a beta error does to the body.
torch::Tensor restShapeError(const BodyTensors& body, const torch::Tensor& betas,
                             const torch::Tensor& truth);
// The mean relative edge-length error of the same rest-pose shapes (MPERE's shape part: at the
// true pose, a body's MPERE comes from its betas alone).
torch::Tensor restShapeEdgeError(const BodyTensors& body, const torch::Tensor& betas,
                                 const torch::Tensor& truth);

// Weights file: an archive with "format", "body_model_hash", "config", the module under
// "model" and the shape head (when the config has one) under "shape_head". readWeightsHeader
// throws InputError for a foreign file or another body model.
void writeModule(torch::serialize::OutputArchive& archive, LidarHmrModule& module,
                 ShapeHead& shape_head, const NetConfig& config, const std::string& model_hash);
NetConfig readWeightsHeader(torch::serialize::InputArchive& archive, const std::string& model_hash,
                            const std::string& what);

torch::Tensor toTensor(const Points3& p);  // V x 3 double
Points3 toPoints(const torch::Tensor& t);  // n x 3 (any float dtype)

}  // namespace hmr::net

#include "hmr/net/lidar_hmr.h"
#include "hmr/solve/mesh_ik.h"

namespace hmr {
struct LidarHmrNet::Impl {
  std::shared_ptr<const BodyModel> model;
  NetConfig config;
  std::string model_hash;
  net::BodyTensors body;
  net::LidarHmrModule module{nullptr};  // holds &body: Impl never moves (behind a unique_ptr)
  net::ShapeHead shape_head{nullptr};   // null unless config.shape_head
  // Inference's MeshIK: the solve layer's, with the layer's sweeps and rounds (what net::meshIk
  // computes, within 1 mm on model meshes without the polish: Net.MeshIkAgreesWithTheSolveLayer),
  // then the polish against the MRN mesh and the PRN joints (NetConfig::ik_polish_iterations);
  // no autograd bookkeeping, no batched small SVDs: a few ms a person instead of the layer's 30-36.
  std::unique_ptr<MeshIk> ik;
  std::unique_ptr<MeshIk> ik_prior;  // the polish with the pose prior (null: ik_pose_weight 0)
};
}  // namespace hmr
