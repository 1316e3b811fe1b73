#pragma once
// The collectives of data-parallel training on libtorch's c10d: a TCPStore rendezvous served by
// rank 0 and a Gloo process group; every operation fails after the configured timeout with an
// hmr::IoError that names the operation, the rank and what to do (no hang when a rank dies or
// stops). A world of one process runs no collective at all. Private to the net layer.
#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <vector>

#include "hmr/net/distributed.h"

namespace hmr::net {

class Collective {
 public:
  explicit Collective(const DistributedConfig& config);  // joins the rendezvous (world > 1)
  ~Collective();
  Collective(const Collective&) = delete;
  Collective& operator=(const Collective&) = delete;

  int rank() const { return config_.rank; }
  int size() const { return config_.world_size; }
  bool root() const { return config_.rank == 0; }

  // Sums tensors over the ranks in place: one flat allreduce for all of them, in the first
  // one's type.
  void sum(std::vector<torch::Tensor>& tensors, const char* what);
  // Every rank's value, by rank.
  std::vector<std::int64_t> gather(std::int64_t value, const char* what);
  // True on every rank when `flag` is true on any.
  bool any(bool flag, const char* what);

 private:
  struct Impl;
  DistributedConfig config_;
  std::unique_ptr<Impl> impl_;
};

// A checksum of the tensors' bytes (FNV-1a), to check that the ranks hold the same weights.
std::int64_t checksum(const std::vector<torch::Tensor>& tensors);

}  // namespace hmr::net
