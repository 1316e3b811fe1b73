#include "hmr/body/model_npz.h"

#include <gtest/gtest.h>

#include "fixtures.h"
#include "hmr/core/error.h"
#include "hmr/io/npy.h"
#include "synthetic_model.h"
#include "test_util.h"
#include "zip_writer.h"

namespace hmr {
namespace {

TEST(ModelNpz, LoadsAnSmplLayoutArchive) {
  test::TempDir dir;
  test::StickModelOptions o;
  o.shape_components = 300;  // as SMPL v1.1
  o.posedirs = true;
  test::writeStickModelNpz(dir / "stick.npz", o);
  const BodyModel m = loadBodyModel(dir / "stick.npz");
  EXPECT_EQ(m.numVertices(), 144);
  EXPECT_EQ(m.numBetas(), 10);
  EXPECT_TRUE(m.hasPoseBlendShapes());
  EXPECT_EQ(m.data().parents, kSmplParents);
  EXPECT_EQ(m.data().faces.rows(), 24 * 8);
  // No stored hierarchy: it is built on load.
  EXPECT_GT(m.data().hierarchy.numLevels(), 1);
}

TEST(ModelNpz, AcceptsOtherIntegerAndFloatWidths) {
  test::TempDir dir;
  test::StickModelOptions o;
  o.faces_uint32 = false;
  o.shapedirs_float32 = false;
  test::writeStickModelNpz(dir / "stick.npz", o);
  EXPECT_EQ(loadBodyModel(dir / "stick.npz").numVertices(), 144);
}

TEST(ModelNpz, SaveLoadRoundTripKeepsEverything) {
  test::TempDir dir;
  test::StickModelOptions o;
  o.posedirs = true;
  test::writeStickModelNpz(dir / "stick.npz", o);
  const BodyModel a = loadBodyModel(dir / "stick.npz");
  BodyModelData d = a.data();
  d.mirror.resize(static_cast<std::size_t>(a.numVertices()));
  for (std::size_t i = 0; i < d.mirror.size(); ++i) d.mirror[i] = static_cast<int>(i);
  saveBodyModel(dir / "copy.npz", d);
  const BodyModel b = loadBodyModel(dir / "copy.npz");
  EXPECT_EQ(b.data().v_template, a.data().v_template);
  EXPECT_EQ(b.data().faces, a.data().faces);
  EXPECT_EQ(b.data().shapedirs, a.data().shapedirs);
  EXPECT_EQ(b.data().posedirs, a.data().posedirs);
  EXPECT_TRUE(b.data().j_regressor.isApprox(a.data().j_regressor));
  EXPECT_TRUE(b.data().weights.isApprox(a.data().weights));
  EXPECT_EQ(b.data().mirror, d.mirror);
  ASSERT_EQ(b.data().hierarchy.numLevels(), a.data().hierarchy.numLevels());
  for (int l = 1; l < a.data().hierarchy.numLevels(); ++l) {
    EXPECT_EQ(b.data().hierarchy.level(l).parent, a.data().hierarchy.level(l).parent);
    EXPECT_EQ(b.data().hierarchy.level(l).faces, a.data().hierarchy.level(l).faces);
  }
}

TEST(ModelNpz, BadArchivesGiveClearErrors) {
  test::TempDir dir;
  auto write = [&](const std::string& name, NpzArchive a) {
    writeNpz(dir / name, a, false);
    return dir / name;
  };
  {
    NpzArchive a = test::stickModelArchive();
    a.erase("weights");
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("noweights.npz", a)), InputError,
                          "noweights.npz: missing key 'weights'");
  }
  {
    NpzArchive a = test::stickModelArchive();
    a["weights"].shape = {24, 144};
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("shape.npz", a)), InputError,
                          "key 'weights' has shape (24, 144), expected (144, 24)");
  }
  {
    NpzArchive a = test::stickModelArchive();
    std::vector<double> w = a["weights"].values<double>();
    w[0] = 0.5;
    a["weights"] = NpyArray::fromValues<double>({144, 24}, w);
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("sum.npz", a)), InputError,
                          "field 'weights' row 0 sums to 0.5");
  }
  {
    NpzArchive a = test::stickModelArchive();
    std::vector<double> v = a["v_template"].values<double>();
    v[5] = std::numeric_limits<double>::quiet_NaN();
    a["v_template"] = NpyArray::fromValues<double>({144, 3}, v);
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("nan.npz", a)), InputError,
                          "key 'v_template' holds a non-finite value at element 5");
  }
  {
    NpzArchive a = test::stickModelArchive();
    std::vector<std::uint32_t> f = a["f"].values<std::uint32_t>();
    f[7] = 5000;
    a["f"] = NpyArray::fromValues<std::uint32_t>({f.size() / 3, 3}, f);
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("faces.npz", a)), InputError,
                          "vertex index 5000 at element 7");
  }
  {
    NpzArchive a = test::stickModelArchive();
    a["f"] = NpyArray::fromValues<double>({1, 3}, {0, 1, 2});
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("ffloat.npz", a)), InputError,
                          "key 'f' must be integer");
  }
  {
    NpzArchive a = test::stickModelArchive();
    std::vector<std::int64_t> kin = a["kintree_table"].values<std::int64_t>();
    kin[3] = 7;  // a joint whose parent comes after it
    a["kintree_table"] = NpyArray::fromValues<std::int64_t>({2, 24}, kin);
    HMR_EXPECT_THROW_WITH(loadBodyModel(write("kin.npz", a)), InputError,
                          "gives joint 3 the parent 7");
  }
}

TEST(ModelNpz, ObjectArrayRegressorIsRejectedWithAdvice) {
  // The pickle-derived SMPL .npz stores J_regressor as a pickled scipy matrix ('|O').
  test::TempDir dir;
  std::map<std::string, std::string> entries;
  for (const auto& [key, array] : test::stickModelArchive())
    entries[key + ".npy"] = serializeNpy(array);
  std::string header = "{'descr': '|O', 'fortran_order': False, 'shape': (), }";
  while ((10 + header.size() + 1) % 64 != 0) header.push_back(' ');
  header.push_back('\n');
  entries["J_regressor.npy"] = std::string("\x93NUMPY\x01\x00", 8) +
                               static_cast<char>(header.size()) + '\0' + header + "\x80\x02pickle";
  test::writeZip(dir / "obj.npz", entries);
  try {
    loadBodyModel(dir / "obj.npz");
    ADD_FAILURE() << "expected an error";
  } catch (const InputError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("obj.npz, key 'J_regressor' is an object array"), std::string::npos) << msg;
    EXPECT_NE(msg.find("dense"), std::string::npos) << msg;
  }
}

// SMPL-layout models as numpy wrote them (../shared/fixtures/npz-from-numpy, see expected.json):
// stored, deflated, and with the keys official SMPL+H / SMPL-X files add (0-d unicode strings,
// hand components, Fortran-order arrays), which the loader skips.
TEST(ModelNpzFromNumpy, OfficialLayoutsLoadWithTheValuesNumpyWrote) {
  HMR_LOAD_FIXTURES_OR_SKIP(expected, "npz-from-numpy");
  const std::filesystem::path dir = test::fixtureDir("npz-from-numpy");
  const NpzArchive raw = readNpz(dir / "smpl_layout_stored.npz");
  const auto vt = raw.at("v_template").values<double>();
  const auto sd = raw.at("shapedirs").values<double>();
  const auto pd = raw.at("posedirs").values<double>();
  const auto jr = raw.at("J_regressor").values<double>();
  const auto w = raw.at("weights").values<double>();
  const auto f = raw.at("f").values<std::int64_t>();
  for (const char* name :
       {"smpl_layout_stored.npz", "smpl_layout_deflated.npz", "smpl_layout_with_extras.npz"}) {
    SCOPED_TRACE(name);
    ASSERT_TRUE(expected.contains(name));
    const BodyModel m = loadBodyModel(dir / name);
    const BodyModelData& d = m.data();
    ASSERT_EQ(m.numVertices(), 40);
    EXPECT_EQ(m.numBetas(), 10);
    EXPECT_TRUE(m.hasPoseBlendShapes());
    EXPECT_EQ(d.parents[0], -1);  // kintree_table's 4294967295
    for (int k = 0; k < 40; ++k)
      for (int c = 0; c < 3; ++c) {
        EXPECT_EQ(d.v_template(k, c), vt[static_cast<std::size_t>(3 * k + c)]);
        for (int b = 0; b < 10; ++b)
          EXPECT_EQ(d.shapedirs(3 * k + c, b), sd[static_cast<std::size_t>((3 * k + c) * 10 + b)]);
        EXPECT_EQ(d.posedirs(3 * k + c, 206),
                  pd[static_cast<std::size_t>((3 * k + c) * 207 + 206)]);
      }
    ASSERT_EQ(d.faces.rows(), 60);
    for (int r = 0; r < 60; ++r)
      for (int c = 0; c < 3; ++c) EXPECT_EQ(d.faces(r, c), f[static_cast<std::size_t>(3 * r + c)]);
    for (int j = 0; j < kNumJoints; ++j)
      for (int v = 0; v < 40; ++v) {
        EXPECT_EQ(d.j_regressor.coeff(j, v), jr[static_cast<std::size_t>(j * 40 + v)]);
        EXPECT_EQ(d.weights.coeff(v, j), w[static_cast<std::size_t>(v * kNumJoints + j)]);
      }
  }
  // Neither of the other fixtures is a body model; the pickled one is refused without unpickling.
  HMR_EXPECT_THROW_WITH(loadBodyModel(dir / "dtypes.npz"), InputError,
                        "dtypes.npz: missing key 'v_template'");
  HMR_EXPECT_THROW_WITH(loadBodyModel(dir / "object_array.npz"), InputError,
                        "object_array.npz: missing key 'v_template'");
}

}  // namespace
}  // namespace hmr
