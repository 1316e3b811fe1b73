// Rewrites one file of each kind the project writes, forever, version after version, through
// the project's writers (all atomic: hmr/core/atomic_file.h). The durability test kills it
// with SIGKILL at random moments and checks what is left on disk.
//   durability_writer DIR FIRST_VERSION
// Version v: result.json (an hmr run result, id "v<v>"), config.json (a sensor named "v<v>"),
// shard.npz (a synthetic shard: 100k values all v), model.npz (a body model whose template's
// first coordinate is v), frame.pcd (50k points with x = v), mesh.ply (vertices all v),
// project.json (a studio annotation project whose person has id v, changed by "v<v>").
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "document.h"
#include "hmr/body/model_npz.h"
#include "hmr/io/json_file.h"
#include "hmr/io/mesh_io.h"
#include "hmr/io/npy.h"
#include "hmr/io/point_cloud.h"
#include "hmr/plugins/builtin_readers.h"
#include "hmr/scene/pipeline.h"
#include "hmr/sim/sensor.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: durability_writer DIR FIRST_VERSION\n");
    return 2;
  }
  const std::filesystem::path dir = argv[1];
  std::filesystem::create_directories(dir);
  hmr::BodyModelData model = hmr::loadBodyModel(dir / "stick.npz").data();
  hmr::PointCloud cloud;
  cloud.points.assign(50000, Eigen::Vector3f::Zero());
  hmr::Points3 mesh(20000, 3);
  // The studio's document over a one-frame input, its frame loaded with one person.
  hmr::builtinReaders();
  hmr::PointCloud tiny;
  tiny.points.assign(10, Eigen::Vector3f(5, 0, 0));
  std::filesystem::create_directories(dir / "input");
  hmr::writePcd(dir / "input" / "f.pcd", tiny);
  hmr::studio::Document doc(
      std::make_shared<const hmr::BodyModel>(hmr::loadBodyModel(dir / "stick.npz")), nullptr);
  doc.open(dir / "input", {});
  hmr::studio::StudioFrame frame;
  frame.loaded = true;
  frame.frame.cloud = tiny;
  frame.persons.emplace_back();
  doc.install(0, std::move(frame));
  std::printf("ready\n");  // the killer's clock starts now (loading takes a while)
  std::fflush(stdout);
  for (long v = std::stol(argv[2]);; ++v) {
    std::string name = "v";  // (not "v" + ...: GCC 12 warns wrongly, -Wrestrict)
    name += std::to_string(v);
    hmr::FrameResult r;
    r.id = name;
    r.points = static_cast<std::size_t>(v);
    hmr::writeJsonFile(dir / "result.json", hmr::frameResultToJson(r));
    hmr::SensorModel sensor = hmr::builtinSensor("vlp16");
    sensor.name = name;
    hmr::writeJsonFile(dir / "config.json", hmr::sensorToJson(sensor));
    hmr::writeNpz(dir / "shard.npz",
                  {{"values", hmr::NpyArray::fromValues<double>(
                                  {100000}, std::vector<double>(100000, static_cast<double>(v)))}});
    model.v_template(0, 0) = static_cast<double>(v);
    hmr::saveBodyModel(dir / "model.npz", model);
    for (auto& p : cloud.points) p.x() = static_cast<float>(v);
    hmr::writePcd(dir / "frame.pcd", cloud);
    mesh.setConstant(static_cast<double>(v));
    hmr::writeMesh(dir / "mesh.ply", mesh, hmr::Faces3(0, 3));
    hmr::studio::StudioPerson& person = doc.frame(0).persons.front();
    person.result.id = static_cast<int>(v);
    person.changed_by = name;
    doc.saveProject(dir / "project.json");
    if (v == std::stol(argv[2])) {
      std::printf("wrote every file\n");  // the first run is killed only after this
      std::fflush(stdout);
    }
  }
}
