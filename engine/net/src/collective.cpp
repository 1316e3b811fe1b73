// Data-parallel collectives on c10d's TCPStore and ProcessGroupGloo (compiled with
// USE_C10D_GLOO; Debian's libtorch_cpu carries both, the headers need libgloo-dev).
#include "collective.h"

#include <fmt/format.h>

#include <chrono>
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>

#include "hmr/core/error.h"
#include "hmr/core/log.h"

namespace hmr::net {

struct Collective::Impl {
  c10::intrusive_ptr<c10d::Store> store;
  c10::intrusive_ptr<c10d::ProcessGroupGloo> group;
};

namespace {

[[noreturn]] void lost(const DistributedConfig& c, const char* what, const std::exception& e) {
  std::string message = e.what();
  if (const auto* torch_error = dynamic_cast<const c10::Error*>(&e))
    message = torch_error->what_without_backtrace();
  if (const std::size_t nl = message.find('\n'); nl != std::string::npos) message.resize(nl);
  throw IoError(fmt::format(
      "distributed training: {} failed on rank {} of {} ({}:{}, timeout {} s): {}. Another rank "
      "stopped, was killed or cannot be reached; start all ranks again with --resume (the run "
      "folder's last checkpoint)",
      what, c.rank, c.world_size, c.master_addr, c.master_port, c.timeout_s, message));
}

template <typename F>
auto guarded(const DistributedConfig& c, const char* what, F&& f) {
  try {
    return f();
  } catch (const std::exception& e) {
    lost(c, what, e);
  }
}

}  // namespace

Collective::Collective(const DistributedConfig& config) : config_(config) {
  requireValid(config.Check(), "distributed training");
  if (config.world_size == 1) return;
  impl_ = std::make_unique<Impl>();
  const auto timeout =
      std::chrono::milliseconds(static_cast<std::int64_t>(config.timeout_s * 1000));
  guarded(config_, "the rendezvous", [&] {
    c10d::TCPStoreOptions o;
    o.port = static_cast<std::uint16_t>(config.master_port);
    o.isServer = config.rank == 0 && !config.agent_store;
    o.numWorkers = config.world_size;
    o.waitWorkers = true;
    o.timeout = timeout;
    impl_->store = c10::make_intrusive<c10d::TCPStore>(config.master_addr, o);
    auto options = c10d::ProcessGroupGloo::Options::create();
    options->timeout = timeout;
    // torch's convention: GLOO_SOCKET_IFNAME names the interface (multi-homed nodes); else the
    // address this host's name resolves to.
    const char* ifname = std::getenv("GLOO_SOCKET_IFNAME");
    options->devices.push_back(ifname != nullptr && *ifname != '\0'
                                   ? c10d::ProcessGroupGloo::createDeviceForInterface(ifname)
                                   : c10d::ProcessGroupGloo::createDefaultDevice());
    impl_->group = c10::make_intrusive<c10d::ProcessGroupGloo>(impl_->store, config.rank,
                                                               config.world_size, options);
    return 0;
  });
  logger().info("distributed training: rank {} of {} (local rank {}, {}), rendezvous {}:{}",
                config.rank, config.world_size, config.local_rank, config.launcher,
                config.master_addr, config.master_port);
}

Collective::~Collective() = default;

void Collective::sum(std::vector<torch::Tensor>& tensors, const char* what) {
  if (!impl_ || tensors.empty()) return;
  std::vector<torch::Tensor> flat;
  for (const auto& t : tensors)
    flat.push_back(t.detach().to(tensors[0].scalar_type()).reshape({-1}));
  std::vector<torch::Tensor> buffer = {torch::cat(flat)};
  guarded(config_, what, [&] {
    impl_->group->allreduce(buffer)->wait();
    return 0;
  });
  std::int64_t at = 0;
  for (auto& t : tensors) {
    const std::int64_t n = t.numel();
    t.copy_(buffer[0].slice(0, at, at + n).view(t.sizes()));
    at += n;
  }
}

std::vector<std::int64_t> Collective::gather(std::int64_t value, const char* what) {
  if (!impl_) return {value};
  std::vector<torch::Tensor> in = {torch::full({1}, value, torch::kInt64)};
  std::vector<std::vector<torch::Tensor>> out(1);
  for (int r = 0; r < size(); ++r) out[0].push_back(torch::zeros({1}, torch::kInt64));
  guarded(config_, what, [&] {
    impl_->group->allgather(out, in)->wait();
    return 0;
  });
  std::vector<std::int64_t> values;
  for (const auto& t : out[0]) values.push_back(t.item<std::int64_t>());
  return values;
}

bool Collective::any(bool flag, const char* what) {
  if (!impl_) return flag;
  std::vector<torch::Tensor> v = {torch::full({1}, flag ? 1.0f : 0.0f)};
  sum(v, what);
  return v[0].item<float>() > 0;
}

std::int64_t checksum(const std::vector<torch::Tensor>& tensors) {
  std::uint64_t h = 1469598103934665603ull;
  for (const auto& t : tensors) {
    const torch::Tensor c = t.detach().contiguous();
    const auto* p = static_cast<const unsigned char*>(c.data_ptr());
    const std::size_t n = static_cast<std::size_t>(c.numel()) * c.element_size();
    for (std::size_t i = 0; i < n; ++i) h = (h ^ p[i]) * 1099511628211ull;
  }
  return static_cast<std::int64_t>(h);
}

}  // namespace hmr::net
