#include "network_body.h"

namespace hmr::app {

NetworkBody networkBody(const NetResult& r) {
  NetworkBody b;
  b.params = r.params;
  b.joints = r.joints;
  b.vertices = r.vertices;
  b.prn_joints = r.prn_joints;
  b.has_prn_joints = true;
  double sum = 0;
  for (const float c : r.person_confidence) sum += c;
  b.person_confidence =
      r.person_confidence.empty() ? 0.0 : sum / static_cast<double>(r.person_confidence.size());
  b.point_confidence = r.person_confidence;
  return b;
}

BodyNetwork bodyNetwork(std::shared_ptr<const LidarHmrNet> net) {
  return [net = std::move(net)](const PointCloud& crop) { return networkBody(net->infer(crop)); };
}

}  // namespace hmr::app
