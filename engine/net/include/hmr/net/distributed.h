#pragma once
// Where a training process stands in a data-parallel run: its rank, the world size and the
// rendezvous (rank 0 serves a c10d TCPStore at master_addr:master_port; every collective
// runs on libtorch's Gloo process group). No libtorch here.
//
// The launchers people already use set it through the environment:
//  - torchrun (and `python -m torch.distributed.launch`, mpirun wrappers that copy its
//    convention): RANK, WORLD_SIZE, LOCAL_RANK, MASTER_ADDR, MASTER_PORT, and
//    TORCHELASTIC_USE_AGENT_STORE when torchrun's agent already serves the store;
//  - Slurm's srun: SLURM_PROCID, SLURM_STEP_NUM_TASKS (set by srun only, so a batch script
//    that calls `hmr train` without srun stays one process), SLURM_LOCALID, and the first
//    host of SLURM_STEP_NODELIST / SLURM_NODELIST (else SLURM_LAUNCH_NODE_IPADDR) as master;
//    the port is MASTER_PORT, else 29500 + SLURM_JOB_ID % 1000, so two jobs on one node do
//    not collide.
// torchrun's variables win over Slurm's (torchrun under srun); explicit flags win over both.
#include <functional>
#include <optional>
#include <string>

namespace hmr {

struct DistributedConfig {
  int rank = 0;
  int world_size = 1;  // 1: a single process, no collective at all (today's training)
  int local_rank = 0;  // rank on its node (logged; CPU training uses no device index)
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  double timeout_s = 300;  // every rendezvous and collective fails after this (no hang)
  // The store at master_addr:master_port is already served (torchrun's agent store,
  // TORCHELASTIC_USE_AGENT_STORE=True): rank 0 joins it as a client instead of serving it.
  bool agent_store = false;
  std::string launcher = "single";  // "single", "torchrun", "slurm" or "flags": who set it
  std::string Check() const;        // "" when valid (hmr/core/error.h)
  bool operator==(const DistributedConfig&) const = default;
};

// A variable of the environment, or none.
using EnvironmentLookup = std::function<std::optional<std::string>(const std::string&)>;
EnvironmentLookup processEnvironment();  // std::getenv

// The configuration the environment describes (world size 1 when no launcher set one);
// hmr::InputError naming the variable when one is not a number or out of range.
DistributedConfig distributedFromEnvironment(const EnvironmentLookup& env = processEnvironment());

// The first host of a Slurm host list: "node[03-05,9],gpu1" -> "node03", "a,b" -> "a".
std::string firstSlurmHost(const std::string& nodelist);

}  // namespace hmr
