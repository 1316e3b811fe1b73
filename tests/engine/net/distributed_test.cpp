// Where a training process stands in a data-parallel run, from the launchers' environments.
#include "hmr/net/distributed.h"

#include <gtest/gtest.h>

#include <map>

#include "hmr/core/error.h"

namespace hmr {
namespace {

EnvironmentLookup environment(std::map<std::string, std::string> vars) {
  return [vars](const std::string& name) -> std::optional<std::string> {
    const auto it = vars.find(name);
    if (it == vars.end()) return std::nullopt;
    return it->second;
  };
}

TEST(Distributed, NoLauncherIsOneProcess) {
  const DistributedConfig c = distributedFromEnvironment(environment({}));
  EXPECT_EQ(c.world_size, 1);
  EXPECT_EQ(c.rank, 0);
  EXPECT_EQ(c.launcher, "single");
  // A Slurm batch script without srun: SLURM_NTASKS but no step, still one process.
  EXPECT_EQ(distributedFromEnvironment(environment({{"SLURM_NTASKS", "8"}, {"SLURM_PROCID", "0"}}))
                .world_size,
            1);
}

TEST(Distributed, TorchrunsVariables) {
  const DistributedConfig c = distributedFromEnvironment(
      environment({{"WORLD_SIZE", "4"},
                   {"RANK", "3"},
                   {"LOCAL_RANK", "1"},
                   {"MASTER_ADDR", "node7"},
                   {"MASTER_PORT", "1234"},
                   {"SLURM_STEP_NUM_TASKS", "2"},
                   {"SLURM_PROCID", "0"}}));  // torchrun under srun: torchrun's win
  EXPECT_EQ(c.launcher, "torchrun");
  EXPECT_EQ(c.world_size, 4);
  EXPECT_EQ(c.rank, 3);
  EXPECT_EQ(c.local_rank, 1);
  EXPECT_EQ(c.master_addr, "node7");
  EXPECT_EQ(c.master_port, 1234);
  EXPECT_FALSE(c.agent_store);
  EXPECT_TRUE(distributedFromEnvironment(
                  environment({{"WORLD_SIZE", "2"}, {"TORCHELASTIC_USE_AGENT_STORE", "True"}}))
                  .agent_store);
}

TEST(Distributed, SrunsVariables) {
  DistributedConfig c =
      distributedFromEnvironment(environment({{"SLURM_STEP_NUM_TASKS", "8"},
                                              {"SLURM_PROCID", "5"},
                                              {"SLURM_LOCALID", "1"},
                                              {"SLURM_STEP_NODELIST", "gpu[07-10,12],cpu1"},
                                              {"SLURM_NODELIST", "other"},
                                              {"SLURM_JOB_ID", "123456"}}));
  EXPECT_EQ(c.launcher, "slurm");
  EXPECT_EQ(c.world_size, 8);
  EXPECT_EQ(c.rank, 5);
  EXPECT_EQ(c.local_rank, 1);
  EXPECT_EQ(c.master_addr, "gpu07");
  EXPECT_EQ(c.master_port, 29500 + 456);
  c = distributedFromEnvironment(environment({{"SLURM_STEP_NUM_TASKS", "2"},
                                              {"SLURM_PROCID", "1"},
                                              {"SLURM_LAUNCH_NODE_IPADDR", "10.0.0.3"},
                                              {"MASTER_PORT", "4000"}}));
  EXPECT_EQ(c.master_addr, "10.0.0.3");
  EXPECT_EQ(c.master_port, 4000);
}

TEST(Distributed, SlurmHostLists) {
  EXPECT_EQ(firstSlurmHost("node[03-05,9],gpu1"), "node03");
  EXPECT_EQ(firstSlurmHost("a,b[1-2]"), "a");
  EXPECT_EQ(firstSlurmHost("single"), "single");
  EXPECT_EQ(firstSlurmHost("n[4]"), "n4");
}

TEST(Distributed, BadValuesNameTheVariable) {
  const auto message = [](std::map<std::string, std::string> vars) {
    try {
      distributedFromEnvironment(environment(std::move(vars)));
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(message({{"WORLD_SIZE", "two"}}).find("WORLD_SIZE='two'"), std::string::npos);
  EXPECT_NE(message({{"WORLD_SIZE", "2"}, {"RANK", "2"}}).find("RANK='2'"), std::string::npos);
  EXPECT_NE(message({{"WORLD_SIZE", "2"}, {"MASTER_PORT", "70000"}}).find("MASTER_PORT"),
            std::string::npos);
  EXPECT_NE(message({{"SLURM_STEP_NUM_TASKS", "2"}}).find("SLURM_PROCID"), std::string::npos);
  DistributedConfig c;
  c.world_size = 2;
  c.rank = 2;
  EXPECT_NE(c.Check().find("rank"), std::string::npos);
}

}  // namespace
}  // namespace hmr
