// Writes the fuzzers' seed corpora with the project's own writers: OUT/<harness>/seed_N.
// Run by scripts/fuzz.sh before fuzzing.
#include <pcl/io/pcd_io.h>
#include <pcl/point_types.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "hmr/body/body_params.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/io/point_cloud.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/sensor.h"
#include "las_writer.h"
#include "synthetic_model.h"

namespace fs = std::filesystem;
using namespace hmr;

namespace {

fs::path out_dir;
int written = 0;

void seed(const std::string& harness, const std::string& bytes) {
  fs::create_directories(out_dir / harness);
  std::ofstream(out_dir / harness / ("seed_" + std::to_string(written++)), std::ios::binary)
      << bytes;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

// Writes with `write` to a scratch file and returns its bytes.
template <class F>
std::string viaFile(const std::string& name, F&& write) {
  const fs::path p = out_dir / ".scratch" / name;
  fs::create_directories(p.parent_path());
  write(p);
  return slurp(p);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: make_fuzz_seeds OUT_DIR\n");
    return 2;
  }
  out_dir = argv[1];
  // npy / npz: arrays of several types, and a small body model.
  seed("npy", serializeNpy(NpyArray::fromValues<double>({2, 3}, {1, 2, 3, 4, 5, 6})));
  seed("npy", serializeNpy(NpyArray::fromValues<std::int32_t>({4}, {1, -2, 3, 4})));
  seed("npy", serializeNpy(NpyArray::fromValues<float>({1, 2, 2}, {0.5f, 1, 2, 3})));
  NpzArchive a{{"x", NpyArray::fromValues<double>({3}, {1, 2, 3})},
               {"f", NpyArray::fromValues<std::int64_t>({1, 3}, {0, 1, 2})}};
  seed("npz", viaFile("a.npz", [&](const fs::path& p) { writeNpz(p, a, false); }));
  seed("npz", viaFile("b.npz", [&](const fs::path& p) { writeNpz(p, a, true); }));
  test::StickModelOptions stick;
  seed("npz", viaFile("m.npz", [&](const fs::path& p) { test::writeStickModelNpz(p, stick); }));
  // Point clouds.
  PointCloud c;
  for (int i = 0; i < 20; ++i) {
    c.points.emplace_back(0.1f * i, 1.0f, -0.5f * i);
    c.intensity.push_back(0.05f * i);
    c.label.push_back(static_cast<std::uint32_t>(i % 3));
  }
  seed("pcd", viaFile("a.pcd", [&](const fs::path& p) { writePcd(p, c); }));
  pcl::PointCloud<pcl::PointXYZI> pc;
  for (const auto& p : c.points) pc.push_back(pcl::PointXYZI(p.x(), p.y(), p.z(), 0.5f));
  seed("pcd",
       viaFile("b.pcd", [&](const fs::path& p) { pcl::io::savePCDFileASCII(p.string(), pc); }));
  seed("pcd", viaFile("c.pcd", [&](const fs::path& p) {
         pcl::io::savePCDFileBinaryCompressed(p.string(), pc);
       }));
  Points3 v(4, 3);
  v << 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1;
  Faces3 f(2, 3);
  f << 0, 1, 2, 0, 2, 3;
  seed("ply", viaFile("a.ply", [&](const fs::path& p) { writeMesh(p, v, f); }));
  seed("ply", viaFile("b.ply", [&](const fs::path& p) { writeMesh(p, v, Faces3(0, 3)); }));
  seed("ply",
       "ply\nformat ascii 1.0\nelement vertex 2\nproperty float x\nproperty float y\nproperty "
       "float z\nproperty uchar intensity\nelement face 1\nproperty list uchar int "
       "vertex_indices\nend_header\n1 2 3 4\n5 6 7 8\n3 0 1 1\n");
  seed("obj", viaFile("a.obj", [&](const fs::path& p) { writeMesh(p, v, f); }));
  seed("obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\ng body\nf 1/1/1 2/2/2 3/3/3 4/4/4\n");
  // KITTI: lengths, label, calibration, scan.
  const std::string label = "Pedestrian 0 0 0 0 0 0 0 1.7 0.6 0.8 1 1.6 10 0.3\n";
  const std::string calib =
      "R0_rect: 1 0 0 0 1 0 0 0 1\nTr_velo_to_cam: 0 -1 0 0 0 0 -1 -0.08 1 0 0 -0.27\n";
  std::string scan;
  for (const auto& p : c.points) {
    const float q[4] = {p.x(), p.y(), p.z(), 0.5f};
    scan.append(reinterpret_cast<const char*>(q), 16);
  }
  std::string kitti(4, '\0');
  kitti[0] = static_cast<char>(label.size());
  kitti[2] = static_cast<char>(calib.size());
  seed("kitti", kitti + label + calib + scan);
  seed("kitti", std::string(4, '\0') + scan);
  // nuScenes: five floats a point, and a boxes export with one pedestrian.
  std::string sweep;
  for (const auto& p : c.points) {
    const float q[5] = {p.x(), p.y(), p.z(), 12.0f, 3.0f};
    sweep.append(reinterpret_cast<const char*>(q), 20);
  }
  const std::string boxes =
      R"({"objects": [{"category": "pedestrian", "center": [1, 2, 0.8], "size_lwh": [0.6, 0.6,)"
      R"( 1.7], "yaw": 0.3, "num_lidar_pts": 40}]})";
  std::string nus(2, '\0');
  nus[0] = static_cast<char>(boxes.size());
  seed("nuscenes", nus + boxes + sweep);
  seed("nuscenes", std::string(2, '\0') + sweep);
  // LAS, every point format.
  const int lengths[] = {20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67};
  for (int format = 0; format <= 10; ++format)
    seed("las",
         test::lasFile(format <= 5 ? 2 : 4, format, lengths[format], {{{1, 2, 3}}, {{4, 5, 6}}}));
  // BVH.
  seed(
      "bvh",
      "HIERARCHY\nROOT Hips\n{\n OFFSET 0 0 0\n CHANNELS 6 Xposition Yposition Zposition Zrotation "
      "Xrotation Yrotation\n JOINT LeftUpLeg\n {\n  OFFSET 0.1 -0.1 0\n  CHANNELS 3 Zrotation "
      "Xrotation Yrotation\n  End Site\n  {\n   OFFSET 0 -0.4 0\n  }\n }\n}\nMOTION\nFrames: 2\n"
      "Frame Time: 0.0333\n0 1 0 0 0 0 10 0 0\n0 1 0.1 5 0 0 20 0 0\n");
  // Configuration JSON.
  for (const auto& name : builtinSensorNames())
    seed("config_json", sensorToJson(builtinSensor(name)).dump());
  BodyParams params;
  params.pose(1, 0) = 0.5;
  params.transl << 1, 2, 3;
  seed("config_json", bodyParamsToJson(params).dump());
  seed("config_json", R"({"joints": {"pelvis": [0, 0, 1], "left_knee": [0.1, 0, 0.5]}})");
  seed("config_json", R"({"joints": [[0,0,1], null, [1,2,3]], "weights": [1, 0, 2]})");
  seed("config_json",
       nlohmann::json{
           {"format", "hmr-persons"},
           {"version", 1},
           {"sensor", sensorToJson(builtinSensor("vlp16"))},
           {"body_model", "openbody"},
           {"seed", 1},
           {"count", 0},
           {"splits", {{"train", nlohmann::json::array()}, {"val", nlohmann::json::array()}}}}
           .dump());
  // Result JSON.
  FrameResult r;
  r.id = "frame_000001";
  r.source = "frame_000001.pcd";
  r.reader = "pcd";
  r.finder = "clusters";
  PersonResult p;
  p.id = 1;
  p.reconstructed = true;
  p.engine = "smplify-cloud";
  p.params = params;
  r.persons = {p, PersonResult{}};
  seed("result_json", frameResultToJson(r).dump(1));
  // Dataset annotation JSON.
  nlohmann::json person = bodyParamsToJson(params);
  person["id"] = 1;
  person["num_points"] = 120;
  person["box"] = {{"center", {1, 2, 0}}, {"size", {0.5, 0.5, 1.7}}, {"yaw", 0.2}};
  seed("dataset_json", nlohmann::json{{"frame", 0}, {"persons", {person}}}.dump());
  seed("dataset_json", nlohmann::json{{"3", bodyParamsToJson(params)}}.dump());
  {  // LiDARHuman26M's SMPL-style pose file
    std::vector<double> pose(params.pose.data(), params.pose.data() + 72);
    seed(
        "dataset_json",
        nlohmann::json{{"beta", std::vector<double>(params.betas.data(), params.betas.data() + 10)},
                       {"pose", pose},
                       {"trans", {params.transl.x(), params.transl.y(), params.transl.z()}}}
            .dump());
  }
  seed("dataset_json",
       R"({"persons": [{"id": 2, "keypoints": {"left_knee": [1, 2, 3], "nose": [0, 0, 0]}}]})");
  seed("dataset_json",
       nlohmann::json{
           {"format", "sloper4d-export"},
           {"version", 1},
           {"frames", {{{"cloud", "points/0.pcd"}, {"pose", std::vector<double>(72, 0.0)}}}}}
           .dump());
  fs::remove_all(out_dir / ".scratch");
  std::printf("wrote %d seeds to %s\n", written, out_dir.c_str());
  return 0;
}
