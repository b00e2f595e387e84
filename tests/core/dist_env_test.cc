// DistEnv::from_environment: the variables torchrun, Slurm wrappers and `dul train --nproc` set,
// and where the store lives under torchrun (docs/scale-out.md).
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/train/distributed.h"

namespace dul {
namespace {

// Sets the variables for the test's lifetime and restores an empty environment for them after.
class Env {
 public:
  explicit Env(const std::vector<std::pair<std::string, std::string>>& vars) {
    for (const char* n : kNames) ::unsetenv(n);
    for (const auto& [k, v] : vars) ::setenv(k.c_str(), v.c_str(), 1);
  }
  ~Env() {
    for (const char* n : kNames) ::unsetenv(n);
  }

 private:
  static constexpr const char* kNames[] = {"WORLD_SIZE",
                                           "RANK",
                                           "LOCAL_RANK",
                                           "MASTER_ADDR",
                                           "MASTER_PORT",
                                           "TORCHELASTIC_USE_AGENT_STORE",
                                           "TORCHELASTIC_RESTART_COUNT",
                                           "DUL_TORCHRUN_STORE"};
};

TEST(DistEnv, ReadsTheLaunchersVariables) {
  Env e({{"WORLD_SIZE", "4"}, {"RANK", "3"}, {"LOCAL_RANK", "1"}, {"MASTER_ADDR", "node0"}, {"MASTER_PORT", "29600"}});
  const DistEnv d = DistEnv::from_environment();
  EXPECT_EQ(d.world, 4);
  EXPECT_EQ(d.rank, 3);
  EXPECT_EQ(d.local_rank, 1);
  EXPECT_EQ(d.master_addr, "node0");
  EXPECT_EQ(d.master_port, 29600);
  EXPECT_TRUE(d.agent_store_prefix.empty());
}

TEST(DistEnv, UnderTorchrunRankZeroServesItsOwnStoreOnePortAboveTheAgentsByDefault) {
  Env e({{"WORLD_SIZE", "4"}, {"RANK", "0"}, {"MASTER_PORT", "29600"}, {"TORCHELASTIC_USE_AGENT_STORE", "True"}});
  const DistEnv d = DistEnv::from_environment();
  EXPECT_EQ(d.master_port, 29601);
  EXPECT_TRUE(d.agent_store_prefix.empty());
}

TEST(DistEnv, UnderTorchrunTheAgentsStoreOnRequestWithTheAttemptsPrefix) {
  Env e({{"WORLD_SIZE", "4"},
         {"RANK", "2"},
         {"MASTER_PORT", "29600"},
         {"TORCHELASTIC_USE_AGENT_STORE", "True"},
         {"TORCHELASTIC_RESTART_COUNT", "3"},
         {"DUL_TORCHRUN_STORE", "agent"}});
  const DistEnv d = DistEnv::from_environment();
  EXPECT_EQ(d.master_port, 29600);
  EXPECT_EQ(d.agent_store_prefix, "/worker/attempt_3");
}

TEST(DistEnv, BadValuesAreErrorsNamingTheVariable) {
  {
    Env e({{"TORCHELASTIC_USE_AGENT_STORE", "True"}, {"DUL_TORCHRUN_STORE", "theirs"}});
    try {
      DistEnv::from_environment();
      FAIL() << "accepted DUL_TORCHRUN_STORE=theirs";
    } catch (const Error& err) {
      EXPECT_NE(std::string(err.what()).find("DUL_TORCHRUN_STORE"), std::string::npos) << err.what();
    }
  }
  {
    Env e({{"WORLD_SIZE", "2"}, {"RANK", "2"}});
    EXPECT_THROW(DistEnv::from_environment(), Error);
  }
  {
    Env e({{"MASTER_PORT", "29x"}});
    EXPECT_THROW(DistEnv::from_environment(), Error);
  }
}

}  // namespace
}  // namespace dul
