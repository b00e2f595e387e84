// Checkpoints that cannot be silently wrong: each defect a hostile or unlucky user can make is
// an error naming the file and the key or tensor (issue 37's reproducers), and a checkpoint
// skipped for one falls back to the one before.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>

#include <torch/optim/adamw.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/checksum.h"
#include "core/io/tensor_io.h"
#include "core/optim/optimizer_state.h"
#include "core/train/checkpoint.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

CheckpointContents integrity_contents(int64_t step) {
  CheckpointContents c;
  c.model = {{"w", torch::arange(64, torch::kFloat)}, {"b", torch::ones({3})}};
  c.optimizer = {{"group0.param0.step", torch::tensor(step, torch::kInt64)},
                 {"group0.param0.exp_avg", torch::zeros({64})}};
  c.state = {{"train", {{"step", step}, {"epoch", 0}}}};
  return c;
}

void expect_read_fails(const std::string& dir, const std::string& what) {
  try {
    read_checkpoint(dir);
    ADD_FAILURE() << "expected an error naming '" << what << "'";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(what), std::string::npos) << e.what();
  }
}

void edit_state(const std::string& dir, const std::function<void(nlohmann::json&)>& edit) {
  nlohmann::json j;
  std::ifstream(dir + "/state.json") >> j;
  edit(j);
  test::write_text(dir + "/state.json", j.dump());
}

TEST(CheckpointIntegrity, StateRecordsEveryTensorsChecksumAndALoadVerifiesThem) {
  test::TempDir d;
  const std::string dir = write_checkpoint(d.file("c"), "step-1", integrity_contents(1));
  nlohmann::json j;
  std::ifstream(dir + "/state.json") >> j;
  ASSERT_TRUE(j["files"]["model.safetensors"].contains("w"));
  ASSERT_TRUE(j["files"]["optimizer.safetensors"].contains("group0.param0.exp_avg"));
  EXPECT_EQ(read_checkpoint(dir).model.size(), 2u);
}

TEST(CheckpointIntegrity, AMissingTensorAnEmptyFileAndAFlippedByteAreNamed) {
  test::TempDir d;
  const std::string dir = write_checkpoint(d.file("c"), "step-1", integrity_contents(1));
  save_safetensors(dir + "/model.safetensors", {{"w", torch::arange(64, torch::kFloat)}});
  expect_read_fails(dir, "model.safetensors: tensor 'b' is missing");

  const std::string dir2 = write_checkpoint(d.file("c"), "step-2", integrity_contents(2));
  save_safetensors(dir2 + "/optimizer.safetensors", {});
  expect_read_fails(dir2, "optimizer.safetensors: tensor 'group0.param0.exp_avg' is missing");

  const std::string dir3 = write_checkpoint(d.file("c"), "step-3", integrity_contents(3));
  test::flip_byte_from_end(dir3 + "/model.safetensors", 5);
  expect_read_fails(dir3, "does not match its recorded checksum");
}

TEST(CheckpointIntegrity, BadStepsAndBadStateAreNamedByKey) {
  test::TempDir d;
  const std::string dir = write_checkpoint(d.file("c"), "step-1", integrity_contents(1));
  edit_state(dir, [](nlohmann::json& j) { j["train"]["step"] = -5; });
  expect_read_fails(dir, "key 'train.step' is -5");
  edit_state(dir, [](nlohmann::json& j) { j["train"]["step"] = "twelve"; });
  expect_read_fails(dir, "key 'train.step' is \"twelve\"");
  test::write_text(dir + "/state.json", "{}");
  expect_read_fails(dir, "key 'train' is missing");
  test::write_text(dir + "/state.json", "{\"train\": ");
  expect_read_fails(dir, "state.json: bad JSON");
}

TEST(CheckpointIntegrity, NanWeightsAreRefusedOnLoad) {
  test::TempDir d;
  CheckpointContents c = integrity_contents(1);
  c.model[1].second[1] = std::numeric_limits<float>::quiet_NaN();
  const std::string dir = write_checkpoint(d.file("c"), "step-1", c);
  expect_read_fails(dir, "tensor 'b' holds NaN or Inf");
}

TEST(CheckpointIntegrity, ACorruptNewestCheckpointIsSkippedAndTheOneBeforeListed) {
  test::TempDir d;
  write_checkpoint(d.file("c"), "step-00000001", integrity_contents(1));
  const std::string newest = write_checkpoint(d.file("c"), "step-00000002", integrity_contents(2));
  ASSERT_EQ(list_checkpoints(d.file("c")).size(), 2u);
  test::write_text(newest + "/state.json", "not json");
  const auto left = list_checkpoints(d.file("c"));
  ASSERT_EQ(left.size(), 1u);
  EXPECT_EQ(fs::path(left.front()).filename(), "step-00000001");
}

TEST(CheckpointIntegrity, OptimizerStateWithoutItsMomentsIsAnErrorNamingTheKey) {
  auto p = torch::zeros({64}, torch::requires_grad());
  torch::optim::AdamW opt({p});
  try {
    load_optimizer_state(opt, {{"group0.param0.step", torch::tensor(int64_t{3})}}, "opt.safetensors");
    ADD_FAILURE() << "expected an error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("opt.safetensors: optimizer state 'group0.param0.exp_avg' is missing"),
              std::string::npos)
        << e.what();
  }
}

// Adam's moments into SGD, or states for more parameters than the optimizer has: refused, naming
// the file and the optimizer, instead of a resume that restarts that state in silence.
TEST(CheckpointIntegrity, AnotherOptimizersStateIsRefusedNamingTheFileAndTheOptimizer) {
  auto p = torch::ones({8}, torch::requires_grad());
  torch::optim::Adam adam({p});
  p.sum().backward();
  adam.step();
  const NamedTensors saved = optimizer_state(adam);
  ASSERT_FALSE(saved.empty());
  torch::optim::SGD sgd({p}, torch::optim::SGDOptions(0.1).momentum(0.9));
  auto expect_refused = [](const std::function<void()>& load, const std::string& key) {
    try {
      load();
      ADD_FAILURE() << "expected an error";
    } catch (const FormatError& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find("opt.safetensors: '" + key + "'"), std::string::npos) << what;
      EXPECT_NE(what.find("'sgd'"), std::string::npos) << what;
    }
  };
  expect_refused([&] { load_optimizer_state(sgd, saved, "opt.safetensors"); }, "group0.param0.exp_avg");
  expect_refused(
      [&] {
        load_optimizer_state(sgd, {{"group0.param1.momentum_buffer", torch::zeros({8})}}, "opt.safetensors");
      },
      "group0.param1.momentum_buffer");
}

// An optimizer type that registered no codec (a subclass counts as its own type): saving it is an
// error naming the type, not a checkpoint without its state.
TEST(CheckpointIntegrity, AnOptimizerWithoutAStateCodecIsNamed) {
  struct Unregistered : torch::optim::SGD {
    using SGD::SGD;
  };
  auto p = torch::ones({2}, torch::requires_grad());
  Unregistered opt({p}, torch::optim::SGDOptions(0.1));
  try {
    optimizer_state(opt);
    ADD_FAILURE() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("Unregistered registers no state codec"), std::string::npos) << e.what();
  }
}

TEST(CheckpointIntegrity, ChecksumSeesEveryByteAndItsPlace) {
  std::vector<unsigned char> b(1000);
  for (size_t i = 0; i < b.size(); ++i) b[i] = static_cast<unsigned char>(i * 7);
  const uint64_t h = checksum64(b.data(), b.size());
  EXPECT_EQ(h, checksum64(b.data(), b.size()));
  for (size_t i : {size_t{0}, size_t{31}, size_t{32}, size_t{500}, size_t{999}}) {
    auto c = b;
    c[i] ^= 1;
    EXPECT_NE(checksum64(c.data(), c.size()), h) << i;
  }
  std::swap(b[0], b[8]);  // the same bytes in another order
  EXPECT_NE(checksum64(b.data(), b.size()), h);
  EXPECT_EQ(checksum_hex(0x0123456789abcdefull), "0123456789abcdef");
}

}  // namespace
}  // namespace dul
