#include "hmr/body/model_npz.h"

#include <fmt/format.h>

#include <set>

#include "hmr/core/error.h"
#include "hmr/io/npy.h"

namespace hmr {
namespace {

using SparseRow = Eigen::SparseMatrix<double, Eigen::RowMajor>;

// The keys loadBodyModel uses (see model_npz.h).
bool isModelKey(const std::string& key) {
  static const std::set<std::string> kKeys = {"v_template",    "f",       "shapedirs",
                                              "posedirs",      "weights", "J_regressor",
                                              "kintree_table", "mirror"};
  return kKeys.count(key) > 0 || key.rfind("hierarchy_parent_", 0) == 0 ||
         key.rfind("hierarchy_faces_", 0) == 0;
}

class Reader {
 public:
  // Only the keys a body model uses are read: official SMPL+H / SMPL-X files also carry 0-d
  // unicode strings (bs_style, bs_type, gender), pickled objects (part2num) and hand or
  // expression arrays, which are skipped unparsed.
  Reader(const std::filesystem::path& path)
      : file_(path.string()), archive_(readNpz(path, isModelKey)) {}

  bool has(const std::string& key) const { return archive_.count(key) > 0; }

  const NpyArray& get(const std::string& key, std::vector<long> shape) const {
    const NpyArray& a = requireKey(
        archive_, key, file_,
        "an SMPL-layout .npz has v_template, f, shapedirs, J_regressor, weights, kintree_table");
    bool ok = a.shape.size() == shape.size();
    for (std::size_t i = 0; ok && i < shape.size(); ++i) {
      ok = shape[i] < 0 || a.shape[i] == static_cast<std::size_t>(shape[i]);
    }
    if (!ok) {
      std::string want, got;
      for (const long d : shape)
        want += (want.empty() ? "" : ", ") + (d < 0 ? std::string("*") : std::to_string(d));
      for (const std::size_t d : a.shape) got += (got.empty() ? "" : ", ") + std::to_string(d);
      throw InputError(
          fmt::format("{}: key '{}' has shape ({}), expected ({})", file_, key, got, want));
    }
    return a;
  }

  std::vector<double> floats(const std::string& key, std::vector<long> shape) const {
    const NpyArray& a = get(key, std::move(shape));
    if (a.dtype != DType::kFloat32 && a.dtype != DType::kFloat64) {
      throw InputError(fmt::format("{}: key '{}' must be floating point, found {}", file_, key,
                                   dtypeDescr(a.dtype)));
    }
    auto v = a.values<double>();
    for (std::size_t i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i]))
        throw InputError(
            fmt::format("{}: key '{}' holds a non-finite value at element {}", file_, key, i));
    }
    return v;
  }

  std::vector<std::int64_t> ints(const std::string& key, std::vector<long> shape) const {
    const NpyArray& a = get(key, std::move(shape));
    if (a.dtype == DType::kFloat32 || a.dtype == DType::kFloat64) {
      throw InputError(
          fmt::format("{}: key '{}' must be integer, found {}", file_, key, dtypeDescr(a.dtype)));
    }
    return a.values<std::int64_t>();
  }

  const std::string& file() const { return file_; }

 private:
  std::string file_;
  NpzArchive archive_;
};

SparseRow denseToSparse(const std::vector<double>& values, Eigen::Index rows, Eigen::Index cols) {
  std::vector<Eigen::Triplet<double>> t;
  for (Eigen::Index r = 0; r < rows; ++r) {
    for (Eigen::Index c = 0; c < cols; ++c) {
      const double v = values[static_cast<std::size_t>(r * cols + c)];
      if (v != 0.0) t.emplace_back(r, c, v);
    }
  }
  SparseRow m(rows, cols);
  m.setFromTriplets(t.begin(), t.end());
  return m;
}

std::vector<double> sparseToDense(const SparseRow& m) {
  std::vector<double> out(static_cast<std::size_t>(m.rows() * m.cols()), 0.0);
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (SparseRow::InnerIterator it(m, r); it; ++it)
      out[static_cast<std::size_t>(r * m.cols() + it.col())] = it.value();
  }
  return out;
}

// (V, 3, B) C-order values -> 3V x B matrix with row 3 v + c.
Eigen::MatrixXd blendShapes(const std::vector<double>& values, Eigen::Index v, Eigen::Index b,
                            Eigen::Index keep) {
  Eigen::MatrixXd m(3 * v, keep);
  for (Eigen::Index r = 0; r < 3 * v; ++r) {
    for (Eigen::Index k = 0; k < keep; ++k) m(r, k) = values[static_cast<std::size_t>(r * b + k)];
  }
  return m;
}

std::vector<double> blendShapeValues(const Eigen::MatrixXd& m) {
  std::vector<double> out(static_cast<std::size_t>(m.size()));
  for (Eigen::Index r = 0; r < m.rows(); ++r) {
    for (Eigen::Index k = 0; k < m.cols(); ++k)
      out[static_cast<std::size_t>(r * m.cols() + k)] = m(r, k);
  }
  return out;
}

Faces3 toFaces(const std::vector<std::int64_t>& values, Eigen::Index vertices,
               const std::string& what) {
  Faces3 f(static_cast<Eigen::Index>(values.size() / 3), 3);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (values[i] < 0 || values[i] >= vertices) {
      throw InputError(fmt::format("{}: vertex index {} at element {} is outside [0, {})", what,
                                   values[i], i, vertices));
    }
    f(static_cast<Eigen::Index>(i / 3), static_cast<Eigen::Index>(i % 3)) =
        static_cast<int>(values[i]);
  }
  return f;
}

}  // namespace

BodyModel loadBodyModel(const std::filesystem::path& path) {
  const Reader r(path);
  BodyModelData d;
  d.name = path.filename().string();
  const auto vt = r.floats("v_template", {-1, 3});
  const auto v = static_cast<Eigen::Index>(vt.size() / 3);
  d.v_template = Eigen::Map<const Points3>(vt.data(), v, 3);
  d.faces = toFaces(r.ints("f", {-1, 3}), v, r.file() + ", key 'f'");
  {
    const NpyArray& sd = r.get("shapedirs", {v, 3, -1});
    const auto b = static_cast<Eigen::Index>(sd.shape[2]);
    d.shapedirs =
        blendShapes(r.floats("shapedirs", {v, 3, -1}), v, b, std::min<Eigen::Index>(b, kMaxBetas));
  }
  if (r.has("posedirs")) d.posedirs = blendShapes(r.floats("posedirs", {v, 3, 207}), v, 207, 207);
  d.j_regressor = denseToSparse(r.floats("J_regressor", {kNumJoints, v}), kNumJoints, v);
  d.weights = denseToSparse(r.floats("weights", {v, kNumJoints}), v, kNumJoints);
  const auto kin = r.ints("kintree_table", {2, kNumJoints});
  for (int k = 0; k < kNumJoints; ++k) {
    const std::int64_t p = kin[static_cast<std::size_t>(k)];
    d.parents[static_cast<std::size_t>(k)] =
        (p < 0 || p >= (std::int64_t{1} << 31)) ? -1 : static_cast<int>(p);
  }
  if (r.has("mirror")) {
    const auto m = r.ints("mirror", {v});
    d.mirror.assign(m.begin(), m.end());
  }
  if (r.has("hierarchy_parent_1")) {
    std::vector<HierarchyLevel> levels(1);
    levels[0].num_vertices = static_cast<int>(v);
    levels[0].faces = d.faces;
    for (int l = 1; r.has(fmt::format("hierarchy_parent_{}", l)); ++l) {
      HierarchyLevel lv;
      const auto parent =
          r.ints(fmt::format("hierarchy_parent_{}", l), {levels.back().num_vertices});
      lv.parent.assign(parent.begin(), parent.end());
      lv.num_vertices = parent.empty()
                            ? 0
                            : static_cast<int>(*std::max_element(parent.begin(), parent.end()) + 1);
      const std::string key = fmt::format("hierarchy_faces_{}", l);
      lv.faces = toFaces(r.ints(key, {-1, 3}), lv.num_vertices, r.file() + ", key '" + key + "'");
      levels.push_back(std::move(lv));
    }
    try {
      d.hierarchy = MeshHierarchy::fromLevels(std::move(levels));
    } catch (const InputError& e) {
      throw InputError(r.file() + ": " + e.what());
    }
  }
  try {
    return BodyModel(std::move(d));
  } catch (const InputError& e) {
    throw InputError(r.file() + ": " + e.what());
  }
}

void saveBodyModel(const std::filesystem::path& path, const BodyModelData& d) {
  const auto v = static_cast<std::size_t>(d.v_template.rows());
  NpzArchive a;
  a["v_template"] = NpyArray::fromValues<double>(
      {v, 3}, std::vector<double>(d.v_template.data(), d.v_template.data() + d.v_template.size()));
  a["f"] = NpyArray::fromValues<std::int32_t>(
      {static_cast<std::size_t>(d.faces.rows()), 3},
      std::vector<std::int32_t>(d.faces.data(), d.faces.data() + d.faces.size()));
  a["shapedirs"] = NpyArray::fromValues<double>(
      {v, 3, static_cast<std::size_t>(d.shapedirs.cols())}, blendShapeValues(d.shapedirs));
  if (d.posedirs.size() > 0)
    a["posedirs"] = NpyArray::fromValues<double>({v, 3, 207}, blendShapeValues(d.posedirs));
  a["J_regressor"] = NpyArray::fromValues<double>({kNumJoints, v}, sparseToDense(d.j_regressor));
  a["weights"] = NpyArray::fromValues<double>({v, kNumJoints}, sparseToDense(d.weights));
  std::vector<std::int64_t> kin(2 * kNumJoints);
  for (int k = 0; k < kNumJoints; ++k) {
    const int p = d.parents[static_cast<std::size_t>(k)];
    kin[static_cast<std::size_t>(k)] = p < 0 ? std::int64_t{4294967295} : p;
    kin[static_cast<std::size_t>(kNumJoints + k)] = k;
  }
  a["kintree_table"] = NpyArray::fromValues<std::int64_t>({2, kNumJoints}, kin);
  if (!d.mirror.empty()) {
    a["mirror"] = NpyArray::fromValues<std::int32_t>(
        {v}, std::vector<std::int32_t>(d.mirror.begin(), d.mirror.end()));
  }
  for (int l = 1; l < d.hierarchy.numLevels(); ++l) {
    const HierarchyLevel& lv = d.hierarchy.level(l);
    a[fmt::format("hierarchy_parent_{}", l)] = NpyArray::fromValues<std::int32_t>(
        {lv.parent.size()}, std::vector<std::int32_t>(lv.parent.begin(), lv.parent.end()));
    a[fmt::format("hierarchy_faces_{}", l)] = NpyArray::fromValues<std::int32_t>(
        {static_cast<std::size_t>(lv.faces.rows()), 3},
        std::vector<std::int32_t>(lv.faces.data(), lv.faces.data() + lv.faces.size()));
  }
  writeNpz(path, a, false);
}

}  // namespace hmr
