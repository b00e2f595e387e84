// scripts/slurm/stage1-array.sbatch run as the tasks of a 3-task array (Slurm's variables set by
// hand, as the script allows): the shards together write exactly the files, with the same bytes,
// that one unsharded run writes, for render-dataset and for priors (sidecars but for their timings).
#include <gtest/gtest.h>

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <map>

#include <nlohmann/json.hpp>

#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

// Every regular file under `root` but the work folder and the locks, by relative path, with its bytes.
std::map<std::string, std::string> shard_files(const std::string& root) {
  std::map<std::string, std::string> out;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    if (it->is_directory() && it->path().filename() == ".work") it.disable_recursion_pending();
    if (!it->is_regular_file()) continue;
    const std::string name = it->path().filename().string();
    if (name.rfind(".dul", 0) == 0 && it->path().extension() == ".lock")
      continue;  // the writers' locks name their holders
    std::string bytes = test::read_text(it->path().string());
    if (it->path().extension() == ".json") {  // a stage-1 sidecar's step timings differ from run to run
      nlohmann::json j = nlohmann::json::parse(bytes);
      if (j.is_object()) j.erase("timings_s");
      bytes = j.dump();
    }
    out[fs::relative(it->path(), root).string()] = bytes;
  }
  return out;
}

int run_array_task(const std::string& step, const std::string& out, int i, int n, const std::string& extra) {
  const std::string cmd = "SLURM_ARRAY_TASK_ID=" + std::to_string(i) + " SLURM_ARRAY_TASK_COUNT=" + std::to_string(n) +
                          " SLURM_CPUS_PER_TASK=2 DUL=" + DUL_EXE + " bash " +
                          test::source_path("scripts/slurm/stage1-array.sbatch") + " " + step + " " +
                          test::tiny_world().root + " " + out + " " + extra + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128;
}

TEST(SlurmArray, ThreeShardsWriteWhatOneRunWrites) {
  test::TempDir d;
  const std::vector<std::pair<std::string, std::string>> steps = {{"render-dataset", "render.finish.output_size=64"},
                                                                  {"priors", ""}};
  for (const auto& [step, extra] : steps) {
    const std::string one = d.file(step + "-1"), three = d.file(step + "-3");
    ASSERT_EQ(run_array_task(step, one, 0, 1, extra), 0) << step;
    for (int i = 0; i < 3; ++i) ASSERT_EQ(run_array_task(step, three, i, 3, extra), 0) << step << " shard " << i;
    const auto a = shard_files(one), b = shard_files(three);
    EXPECT_GT(a.size(), 4u) << step;
    ASSERT_EQ(a.size(), b.size()) << step;
    for (const auto& [rel, bytes] : a) {
      ASSERT_TRUE(b.count(rel)) << step << ": the shards did not write " << rel;
      EXPECT_TRUE(b.at(rel) == bytes) << step << ": " << rel << " differs";
    }
  }
  // Outside an array the script says so.
  const std::string cmd = "env -u SLURM_ARRAY_TASK_ID bash " + test::source_path("scripts/slurm/stage1-array.sbatch") +
                          " priors x y 2>/dev/null";
  const int status = std::system(cmd.c_str());
  EXPECT_NE(WEXITSTATUS(status), 0);
}

}  // namespace
}  // namespace dul
