// Scene data from engine data: meshes, per-face errors, point ownership, metrics.
#include "hmr/widgets/scene.h"

#include <fmt/format.h>

#include <cmath>

#include "hmr/core/error.h"
#include "hmr/io/mesh_io.h"
#include "hmr/metrics/metrics.h"
#include "hmr/scene/localize.h"

namespace hmr::widgets {
namespace {

double meanFinite(const std::vector<double>& values) {
  double sum = 0;
  int n = 0;
  for (double v : values) {
    if (std::isfinite(v)) {
      sum += v;
      ++n;
    }
  }
  return n ? sum / n : 0;
}

Points3 jointsAsPoints(const JointPositions& joints) {
  Points3 p(joints.rows(), 3);
  for (Eigen::Index i = 0; i < joints.rows(); ++i) p.row(i) = joints.row(i);
  return p;
}

}  // namespace

SceneData buildScene(Frame frame, const FrameResult& result, const BodyModel& model) {
  SceneData scene;
  scene.cloud = std::move(frame.cloud);
  scene.faces = model.data().faces;
  scene.is_ground = result.is_ground.size() == scene.cloud.size()
                        ? result.is_ground
                        : removeGround(scene.cloud).is_ground;
  scene.point_owner.assign(scene.cloud.size(), -1);
  for (const PersonResult& r : result.persons)
    scene.persons.push_back(personLayer(r, frame.persons, model));
  for (std::size_t k = 0; k < scene.persons.size(); ++k) assignPoints(scene, k);
  return scene;
}

PersonLayer personLayer(const PersonResult& r, const std::vector<PersonAnnotation>& truths,
                        const BodyModel& model, int level) {
  PersonLayer p;
  p.id = r.id;
  p.box = r.box;
  p.reconstructed = r.reconstructed;
  p.joints = r.joints;
  p.metrics.points = r.num_points;
  p.metrics.distance = r.distance;
  p.metrics.self_mpere = r.self_check_mpere;
  if (!r.reconstructed) return p;
  const Faces3& faces = model.data().faces;
  const BodyOutput body = model.forward(r.params);
  p.vertices = r.vertices.rows() == body.vertices.rows() ? r.vertices : body.vertices;
  Eigen::Vector3d front = body.rotations[0].col(2);
  front.z() = 0;
  if (front.norm() > 1e-6) p.facing = front.normalized();
  const PersonAnnotation* truth = nullptr;
  for (const PersonAnnotation& a : truths) {
    if (a.id == r.annotation_id && a.params) truth = &a;
  }
  // The edges are compared with the true body's, else with the rest pose of the same shape.
  BodyParams rest;
  rest.betas = r.params.betas;
  const BodyOutput reference = model.forward(truth != nullptr ? *truth->params : rest);
  p.face_error = perFaceEdgeError(p.vertices, reference.vertices, faces);
  p.edge_error = perEdgeError(p.vertices, reference.vertices, faces);
  if (truth != nullptr) {
    p.face_error_from_truth = true;
    p.metrics.has_truth = true;
    p.metrics.mpjpe = mpjpe(jointsAsPoints(body.joints), jointsAsPoints(reference.joints));
    p.metrics.mpvpe = mpvpe(p.vertices, reference.vertices);
    p.metrics.mpere = meanFinite(p.face_error);
  } else {
    p.metrics.self_mpere = meanFinite(p.face_error);
  }
  // A coarser level of the stored hierarchy: its mesh and its own edge errors (the metrics stay
  // those of the full mesh).
  const MeshHierarchy& h = model.data().hierarchy;
  if (level > 0 && level < h.numLevels()) {
    p.faces = h.level(level).faces;
    p.vertices = h.coarsen(p.vertices, level);
    const Points3 coarse_reference = h.coarsen(reference.vertices, level);
    p.face_error = perFaceEdgeError(p.vertices, coarse_reference, p.faces);
    p.edge_error = perEdgeError(p.vertices, coarse_reference, p.faces);
  }
  return p;
}

void assignPoints(SceneData& scene, std::size_t k) {
  // Ownership: the non-ground points in a person's box (+5 cm).
  PersonLayer& p = scene.persons[k];
  for (std::size_t i = 0; i < scene.point_owner.size(); ++i) {
    if (scene.point_owner[i] == static_cast<int>(k)) scene.point_owner[i] = -1;
  }
  p.points.clear();
  if (scene.confidence.size() != scene.cloud.size())
    scene.confidence.assign(scene.cloud.size(), -1.0f);
  const double reach = 0.5 * p.box.size.head<2>().norm() + 0.05;
  for (std::size_t i = 0; i < scene.cloud.size(); ++i) {
    const Eigen::Vector3d q = scene.cloud.points[i].cast<double>();
    if (std::abs(q.x() - p.box.center.x()) > reach || std::abs(q.y() - p.box.center.y()) > reach)
      continue;
    if (!scene.is_ground.empty() && scene.is_ground[i]) continue;
    if (!p.box.contains(q, 0.05)) continue;
    p.points.push_back(static_cast<int>(i));
    if (scene.point_owner[i] < 0) scene.point_owner[i] = static_cast<int>(k);
    if (p.vertices.rows() > 0) {
      const double d2 = (p.vertices.rowwise() - q.transpose()).rowwise().squaredNorm().minCoeff();
      scene.confidence[i] =
          std::max(scene.confidence[i], static_cast<float>(std::exp(-d2 / (2 * 0.05 * 0.05))));
    }
  }
}

SceneData meshColumns(const std::vector<std::vector<std::string>>& columns, bool zup) {
  SceneData scene;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    PersonLayer p;
    p.id = static_cast<int>(c);
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e30), hi = -lo;
    for (const std::string& file : columns[c]) {
      TriangleMesh mesh = readMesh(file);
      if (!zup) {  // model frame (x left, y up, z forward) -> z up, facing +x
        for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i) {
          const Eigen::Vector3d v = mesh.vertices.row(i);
          mesh.vertices.row(i) = Eigen::Vector3d(v.z(), v.x(), v.y());
        }
      }
      for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i) {
        lo = lo.cwiseMin(mesh.vertices.row(i).transpose());
        hi = hi.cwiseMax(mesh.vertices.row(i).transpose());
      }
      if (mesh.faces.rows() == 0) {  // a point cloud
        for (Eigen::Index i = 0; i < mesh.vertices.rows(); ++i) {
          p.points.push_back(static_cast<int>(scene.cloud.size()));
          scene.cloud.points.push_back(mesh.vertices.row(i).transpose().cast<float>());
          scene.point_owner.push_back(static_cast<int>(c));
        }
      } else {
        p.vertices = mesh.vertices;
        p.faces = mesh.faces;
        p.reconstructed = true;
      }
    }
    p.box.center = 0.5 * (lo + hi);
    p.box.size = hi - lo;
    if (zup) {
      Eigen::Vector3d to_sensor = -p.box.center;
      to_sensor.z() = 0;
      p.facing = to_sensor.norm() > 1e-6 ? to_sensor.normalized() : Eigen::Vector3d(-1, 0, 0);
    }
    scene.persons.push_back(std::move(p));
  }
  return scene;
}

std::size_t personIndex(const SceneData& scene, int id) {
  std::string ids;
  for (std::size_t k = 0; k < scene.persons.size(); ++k) {
    if (scene.persons[k].id == id) return k;
    ids += (ids.empty() ? "" : ", ") + std::to_string(scene.persons[k].id);
  }
  throw InputError(fmt::format("--person {}: no such person in this frame ({})", id,
                               ids.empty() ? "it has none" : "persons: " + ids));
}

std::string metricsText(const PersonLayer& p) {
  std::string text =
      fmt::format("person {}: {} pts, {:.1f} m", p.id, p.metrics.points, p.metrics.distance);
  if (!p.reconstructed) return text + " | no body";
  if (p.metrics.has_truth) {
    return text + fmt::format("\nMPJPE {:.1f} cm  MPVPE {:.1f} cm  MPERE {:.3f}",
                              100 * p.metrics.mpjpe, 100 * p.metrics.mpvpe, p.metrics.mpere);
  }
  return text + fmt::format("\nself-MPERE {:.3f} (no ground truth)", p.metrics.self_mpere);
}

}  // namespace hmr::widgets
