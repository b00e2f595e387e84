#include <gtest/gtest.h>

#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>

#include <torch/torch.h>

#include "core/error.h"
#include "core/train/checkpoint.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

CheckpointContents contents(int64_t floats) {
  CheckpointContents c;
  c.model = {{"w", torch::ones({floats})}};
  c.optimizer = {{"m", torch::zeros({4})}};
  c.state = {{"train", {{"step", 1}}}};
  return c;
}

// A full disk, made by a file-size limit in a child process (writes past it fail with EFBIG):
// the failed save names the checkpoint, removes its partial copy and keeps the earlier one.
TEST(Checkpoint, AFailedWriteLeavesNoPartialFolderAndKeepsTheEarlierOne) {
  test::TempDir d;
  const std::string root = d.file("checkpoints");
  write_checkpoint(root, "step-1", contents(16));
  const CheckpointContents big = contents(1 << 20);  // 4 MiB of weights, made before the fork (no threads in the child)
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{64 * 1024, 64 * 1024};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    try {
      write_checkpoint(root, "step-2", big);
      ::_exit(2);  // it should not have fitted
    } catch (const Error& e) {
      ::_exit(std::string(e.what()).find("step-2") != std::string::npos ? 0 : 3);
    } catch (...) {
      ::_exit(4);
    }
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << "2: the write succeeded, 3: the message lacks the name, 4: not a dul error";
  std::vector<std::string> left;
  for (const auto& e : fs::directory_iterator(root)) left.push_back(e.path().filename().string());
  ASSERT_EQ(left.size(), 1u) << left.back();
  EXPECT_EQ(left.front(), "step-1");
  EXPECT_EQ(read_checkpoint(root + "/step-1").model.at(0).second.numel(), 16);
}

}  // namespace
}  // namespace dul
