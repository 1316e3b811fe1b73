#pragma once
// The learned engine as the scene pipeline takes it: the one place that sees both the net layer
// (LidarHmrNet) and the scene layer (BodyNetwork), which are siblings. Linked by hmr-net, the
// studio and bench_net (library hmr_network_body, built with the learned engine).
#include <memory>

#include "hmr/net/lidar_hmr.h"
#include "hmr/scene/pipeline.h"

namespace hmr::app {

// The network's answer for one crop: its body, the PRN's joints, the per-point person
// confidences (and their mean) and the first polish's body, where lidar-hmr+fit starts.
NetworkBody networkBody(const NetResult& r);
// `net` on each crop (thread-safe: infer() is const; the pipeline's pool runs persons in
// parallel, so give libtorch one thread each, LidarHmrNet::setThreads(1)).
BodyNetwork bodyNetwork(std::shared_ptr<const LidarHmrNet> net);

}  // namespace hmr::app
