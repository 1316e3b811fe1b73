#include "hmr/io/mesh_io.h"

#include <gtest/gtest.h>

#include "hmr/core/error.h"
#include "test_util.h"

namespace hmr {
namespace {

TriangleMesh tetrahedron() {
  TriangleMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  m.faces.resize(4, 3);
  m.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return m;
}

TEST(MeshIo, RoundTripsObjAndPly) {
  test::TempDir dir;
  const TriangleMesh m = tetrahedron();
  for (const char* name : {"t.obj", "t.ply", "T.PLY"}) {
    writeMesh(dir / name, m.vertices, m.faces);
    const TriangleMesh r = readMesh(dir / name);
    EXPECT_TRUE(r.vertices.isApprox(m.vertices, 1e-6)) << name;
    EXPECT_EQ(r.faces, m.faces) << name;
  }
}

TEST(MeshIo, ReadsObjGroupsAndPolygons) {
  test::TempDir dir;
  test::writeText(dir / "q.obj",
                  "# comment\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\ng body\nf 1/1 2/1 3/1 "
                  "4/1\ng helper\nf -4 -3 -2\n");
  const ObjFile obj = readObj(dir / "q.obj");
  ASSERT_EQ(obj.polygons.size(), 2u);
  EXPECT_EQ(obj.polygons[0], (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(obj.polygons[1], (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(obj.group_names, (std::vector<std::string>{"body", "helper"}));
  EXPECT_EQ(obj.polygon_group, (std::vector<int>{0, 1}));
  EXPECT_EQ(readMesh(dir / "q.obj").faces.rows(), 3);
}

TEST(MeshIo, ReadsAsciiPly) {
  test::TempDir dir;
  test::writeText(dir / "a.ply",
                  "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float "
                  "y\nproperty float z\n"
                  "element face 1\nproperty list uchar int vertex_indices\nend_header\n0 0 0\n1 0 "
                  "0\n0 1 0\n3 0 1 2\n");
  const TriangleMesh m = readMesh(dir / "a.ply");
  EXPECT_EQ(m.vertices.rows(), 3);
  EXPECT_EQ(m.faces.rows(), 1);
}

TEST(MeshIo, BadInputIsReportedWithPlace) {
  test::TempDir dir;
  test::writeText(dir / "bad.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
  HMR_EXPECT_THROW_WITH(readObj(dir / "bad.obj"), InputError,
                        "bad.obj:3: bad vertex reference '7'");
  test::writeText(dir / "nan.obj", "v 0 nan 0\n");
  HMR_EXPECT_THROW_WITH(readObj(dir / "nan.obj"), InputError, "nan.obj:1: bad vertex");
  HMR_EXPECT_THROW_WITH(readMesh(dir / "none.obj"), InputError, "cannot open");
  HMR_EXPECT_THROW_WITH(readMesh(dir / "x.stl"), InputError, "unknown mesh format");
  // A PLY whose header promises more vertices than the file holds.
  test::writeText(dir / "lie.ply",
                  "ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float "
                  "x\nproperty float y\n"
                  "property float z\nelement face 0\nproperty list uchar int "
                  "vertex_indices\nend_header\n123456789012");
  HMR_EXPECT_THROW_WITH(readMesh(dir / "lie.ply"), InputError, "says 1000000 'vertex' items");
  test::writeText(dir / "noply.ply", "hello");
  HMR_EXPECT_THROW_WITH(readMesh(dir / "noply.ply"), InputError, "not a PLY file");
}

TEST(MeshIo, WriterRejectsBadFacesAndFormats) {
  test::TempDir dir;
  TriangleMesh m = tetrahedron();
  m.faces(0, 0) = 9;
  EXPECT_THROW(writeMesh(dir / "x.obj", m.vertices, m.faces), InputError);
  const TriangleMesh ok = tetrahedron();
  HMR_EXPECT_THROW_WITH(writeMesh(dir / "x.stl", ok.vertices, ok.faces), InputError,
                        "unknown mesh format");
}

}  // namespace
}  // namespace hmr
