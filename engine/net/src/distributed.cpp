// The launch environment of a data-parallel run (hmr/net/distributed.h); no libtorch.
#include "hmr/net/distributed.h"

#include <fmt/format.h>

#include <cerrno>
#include <cstdlib>
#include <limits>

#include "hmr/core/error.h"

namespace hmr {
namespace {

long long integerOf(const std::string& name, const std::string& text, long long lo, long long hi) {
  errno = 0;
  char* end = nullptr;
  const long long v = std::strtoll(text.c_str(), &end, 10);
  if (text.empty() || end == nullptr || *end != '\0' || errno != 0 || v < lo || v > hi)
    throw InputError(fmt::format("environment variable {}='{}': expected an integer in {}..{}",
                                 name, text, lo, hi));
  return v;
}

}  // namespace

std::string DistributedConfig::Check() const {
  return OptionCheck()
      .require(world_size >= 1, "world_size", "be >= 1", world_size)
      .require(rank >= 0 && rank < world_size, "rank", "be in 0 .. world_size - 1", rank)
      .require(local_rank >= 0, "local_rank", "be >= 0", local_rank)
      .require(master_port >= 1 && master_port <= 65535, "master_port", "be in 1 .. 65535",
               master_port)
      .require(!master_addr.empty(), "master_addr", "not be empty", master_addr)
      .require(timeout_s > 0, "timeout_s", "be > 0", timeout_s)
      .problem();
}

EnvironmentLookup processEnvironment() {
  return [](const std::string& name) -> std::optional<std::string> {
    const char* v = std::getenv(name.c_str());
    if (v == nullptr) return std::nullopt;
    return std::string(v);
  };
}

std::string firstSlurmHost(const std::string& nodelist) {
  const std::size_t comma = nodelist.find(','), bracket = nodelist.find('[');
  if (bracket == std::string::npos || (comma != std::string::npos && comma < bracket))
    return nodelist.substr(0, comma);
  // prefix[a-b,c]: the prefix and the first number as written (its zero padding kept).
  const std::size_t end = nodelist.find_first_of("-,]", bracket + 1);
  return nodelist.substr(0, bracket) +
         nodelist.substr(bracket + 1,
                         (end == std::string::npos ? nodelist.size() : end) - bracket - 1);
}

DistributedConfig distributedFromEnvironment(const EnvironmentLookup& env) {
  DistributedConfig c;
  constexpr long long kMaxRanks = 1 << 20;
  const auto number = [&](const char* name, long long lo,
                          long long hi) -> std::optional<long long> {
    const std::optional<std::string> v = env(name);
    if (!v) return std::nullopt;
    return integerOf(name, *v, lo, hi);
  };
  const auto port = [&](int fallback) {
    return static_cast<int>(number("MASTER_PORT", 1, 65535).value_or(fallback));
  };
  if (const auto world = number("WORLD_SIZE", 1, kMaxRanks)) {
    c.launcher = "torchrun";
    c.world_size = static_cast<int>(*world);
    c.rank = static_cast<int>(number("RANK", 0, *world - 1).value_or(0));
    c.local_rank = static_cast<int>(number("LOCAL_RANK", 0, kMaxRanks).value_or(0));
    c.master_addr = env("MASTER_ADDR").value_or(c.master_addr);
    c.master_port = port(c.master_port);
    c.agent_store = env("TORCHELASTIC_USE_AGENT_STORE").value_or("") == "True";
  } else if (const auto tasks = number("SLURM_STEP_NUM_TASKS", 1, kMaxRanks)) {
    c.launcher = "slurm";
    c.world_size = static_cast<int>(*tasks);
    const std::optional<long long> rank = number("SLURM_PROCID", 0, *tasks - 1);
    if (!rank && *tasks > 1)
      throw InputError("environment: SLURM_STEP_NUM_TASKS is set but SLURM_PROCID is not");
    c.rank = static_cast<int>(rank.value_or(0));
    c.local_rank = static_cast<int>(number("SLURM_LOCALID", 0, kMaxRanks).value_or(0));
    if (const auto addr = env("MASTER_ADDR")) {
      c.master_addr = *addr;
    } else if (const auto nodes = env("SLURM_STEP_NODELIST") ? env("SLURM_STEP_NODELIST")
                                                             : env("SLURM_NODELIST")) {
      c.master_addr = firstSlurmHost(*nodes);
    } else if (const auto launch = env("SLURM_LAUNCH_NODE_IPADDR")) {
      c.master_addr = *launch;
    }
    const long long job =
        number("SLURM_JOB_ID", 0, std::numeric_limits<long long>::max()).value_or(0);
    c.master_port = port(29500 + static_cast<int>(job % 1000));
  }
  requireValid(c.Check(), "distributed training (from the environment)");
  return c;
}

}  // namespace hmr
