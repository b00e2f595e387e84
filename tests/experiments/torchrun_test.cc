// Scale-out as users launch it: PyTorch's own torchrun (env:// rendezvous, its agent's store)
// starting dul on two node ranks of two processes each, over loopback, against one process with
// the same global batch. torchrun is the one beside the reference interpreter: PyPI's (2.16)
// under scripts/parity.sh ($DUL_REFERENCE_PYTHON); Debian's /usr/bin/torchrun in the suite,
// which cannot start workers on Debian 12 (skipped, saying so). The options are spelled with
// underscores, which every torchrun accepts.
#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <map>

#include <torch/torch.h>

#include "core/io/tensor_io.h"
#include "core/train/checkpoint.h"
#include "core/train/rank_launcher.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

std::map<std::string, torch::Tensor> torchrun_weights(const std::string& checkpoint) {
  std::map<std::string, torch::Tensor> out;
  for (auto& [n, t] : load_safetensors(checkpoint + "/model.safetensors")) out[n] = t;
  return out;
}

std::string torchrun_run_dir(const std::string& runs) { return fs::directory_iterator(runs)->path().string(); }

TEST(Torchrun, TwoNodeRanksOfTwoProcessesEndInTheWeightsOfOneProcess) {
  const std::string torchrun = fs::path(test::reference_python()).parent_path() / "torchrun";
  if (::access(torchrun.c_str(), X_OK) != 0)
    GTEST_SKIP() << "no torchrun beside " << test::reference_python() << " (scripts/parity.sh)";
  // Debian 12's torchrun (torch 1.13 on Python 3.11) cannot start a worker at all: its parsing of
  // the redirect options gives None under Python 3.11's enums. A launcher that cannot launch
  // `true` is a skip, not a failure of dul.
  if (std::system(
          (test::shell_quote(torchrun) + " --nnodes 1 --nproc_per_node 1 --no_python true >/dev/null 2>&1").c_str()) !=
      0)
    GTEST_SKIP()
        << torchrun
        << " cannot start a process (Debian's torch 1.13 torchrun under Python 3.11); scripts/parity.sh runs PyPI's";
  test::TempDir one;
  test::write_text(one.file("train.yaml"), test::tiny_train_config(one.file("runs")));
  // Four ranks of batch 1 against one of batch 4: the same global batches. Plain SGD, as in
  // Trainer.TwoGlooRanksStayIdenticalAndMatchOneRankWithTheSameGlobalBatch.
  const std::vector<std::string> common = {
      "run.threads=1",          "train.epochs=1",         "train.loader.shuffle=false",
      "train.loader.workers=1", "hooks.1.every_steps=3",  "hooks.1.every_rank=true",
      "losses._delete_=true",   "losses.latent.kind=mse", "optim._delete_=true",
      "optim.type=sgd",         "optim.lr=0.05",          "optim.momentum=0"};
  std::vector<std::string> a{"train", one.file("train.yaml"), "train.loader.batch_size=4"};
  a.insert(a.end(), common.begin(), common.end());
  auto r = test::run_dul(a);
  ASSERT_EQ(r.exit_code, 0) << r.err;

  const auto m1 = torchrun_weights(list_checkpoints(torchrun_run_dir(one.file("runs/t")) + "/checkpoints").back());

  // dul's own store (the default) always; the agent's store where dul's LibTorch is the
  // reference's torch (the TCPStore protocols of other versions differ).
  std::vector<std::string> modes{"own"};
  const std::string probe = test::shell_quote(test::reference_python()) +
                            " -c 'import torch,sys; sys.exit(torch.__version__.split(\"+\")[0] != \"" +
                            std::string(TORCH_VERSION) + "\")'";
  if (std::system(probe.c_str()) == 0) modes.push_back("agent");
  for (const std::string& mode : modes) {
    SCOPED_TRACE("DUL_TORCHRUN_STORE=" + mode);
    test::TempDir four;
    test::write_text(four.file("train.yaml"), test::tiny_train_config(four.file("runs")));
    // torchrun --nnodes 2 --node_rank {0,1} --nproc_per_node 2 on loopback, both at once.
    const int port = free_tcp_port();
    std::string dul_args = "train " + test::shell_quote(four.file("train.yaml")) + " train.loader.batch_size=1";
    for (const auto& c : common) dul_args += " " + test::shell_quote(c);
    auto node = [&](int rank) {
      return "DUL_TORCHRUN_STORE=" + mode + " timeout 600 " + test::shell_quote(torchrun) + " --nnodes 2 --node_rank " +
             std::to_string(rank) + " --nproc_per_node 2 --master_addr 127.0.0.1 --master_port " +
             std::to_string(port) + " --no_python " + test::shell_quote(DUL_EXE) + " " + dul_args + " >" +
             test::shell_quote(four.file("node" + std::to_string(rank) + ".log")) + " 2>&1";
    };
    const std::string cmd = "(" + node(0) + ") & n0=$!; (" + node(1) + "); r1=$?; wait $n0; r0=$?; exit $((r0 | r1))";
    const int status = std::system(("bash -c " + test::shell_quote(cmd)).c_str());
    ASSERT_EQ(WIFEXITED(status) ? WEXITSTATUS(status) : 128, 0) << test::read_text(four.file("node0.log")) << "\n---\n"
                                                                << test::read_text(four.file("node1.log"));
    const std::string log0 = test::read_text(four.file("node0.log"));
    EXPECT_NE(log0.find("rank 0 of 4"), std::string::npos) << log0;

    const std::string last = list_checkpoints(torchrun_run_dir(four.file("runs/t")) + "/checkpoints").back();
    const auto r0 = torchrun_weights(last);
    ASSERT_EQ(m1.size(), r0.size());
    for (const std::string suffix : {"-rank1", "-rank2", "-rank3"}) {
      const auto rk = torchrun_weights(last + suffix);
      for (const auto& [n, t] : r0) EXPECT_TRUE(torch::equal(t, rk.at(n))) << "rank " << suffix << " differs at " << n;
    }
    for (const auto& [n, t] : r0)
      EXPECT_TRUE(torch::allclose(t, m1.at(n), 1e-4, 1e-5)) << "one process and four differ at " << n;
  }
}

}  // namespace
}  // namespace dul
