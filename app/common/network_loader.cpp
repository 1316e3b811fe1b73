// hmr-net and the studio: how loadNetwork (resources.h) loads the learned engine.
#include "hmr/body/model_npz.h"
#include "network_body.h"
#include "resources.h"

namespace hmr::app {

void registerNetworkLoader() {
  setNetworkLoader(
      [](const std::filesystem::path& model_path, const std::filesystem::path& weights) {
        auto model = std::make_shared<const BodyModel>(loadBodyModel(model_path));
        auto net = std::make_shared<const LidarHmrNet>(LidarHmrNet::load(weights, model));
        // The pipeline runs persons in parallel on its pool: one libtorch thread per person.
        LidarHmrNet::setThreads(1);
        return bodyNetwork(net);
      });
}

}  // namespace hmr::app
