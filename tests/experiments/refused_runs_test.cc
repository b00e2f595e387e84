// Runs that would train nothing, or go on from a checkpoint that lost a tensor, are errors
// naming the key or the file (issue 37's reproducers), not exit 0.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "core/io/tensor_io.h"
#include "core/train/checkpoint.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

using test::run_dul;

bool said(const test::CliResult& r, const std::string& what) { return (r.err + r.out).find(what) != std::string::npos; }

TEST(RefusedRuns, ABatchLargerThanTheTrainingSetIsAnErrorNotZeroSteps) {
  test::TempDir d;
  test::write_text(d.file("train.yaml"), test::tiny_train_config(d.file("runs")));
  const auto r = run_dul({"train", d.file("train.yaml"), "train.loader.batch_size=1000"});
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_TRUE(said(r, "larger than the training set allows")) << r.err;
  EXPECT_FALSE(said(r, "internal error")) << r.err;
}

TEST(RefusedRuns, ACheckpointMissingATrainedTensorIsNotResumedOrEvaluated) {
  test::TempDir d;
  test::write_text(d.file("train.yaml"), test::tiny_train_config(d.file("runs")));
  ASSERT_EQ(run_dul({"train", d.file("train.yaml"), "train.epochs=1"}).exit_code, 0);
  std::string ckpt;
  for (const auto& run : fs::directory_iterator(d.file("runs/t"))) {
    const auto all = list_checkpoints((run.path() / "checkpoints").string());
    if (!all.empty()) ckpt = all.back();  // the one --resume auto and eval take
  }
  ASSERT_FALSE(ckpt.empty());
  NamedTensors t = load_safetensors(ckpt + "/model.safetensors");
  const std::string dropped = t.back().first;
  t.pop_back();
  save_safetensors(ckpt + "/model.safetensors", t);
  const auto resume = run_dul({"train", d.file("train.yaml"), "train.epochs=2", "--resume", "auto"});
  EXPECT_EQ(resume.exit_code, 1) << resume.err;
  EXPECT_TRUE(said(resume, "model.safetensors: tensor '" + dropped + "' is missing")) << resume.err;
  const auto eval = run_dul({"eval", "--checkpoint", ckpt, "--no-report"});
  EXPECT_EQ(eval.exit_code, 1) << eval.err;
  EXPECT_TRUE(said(eval, "tensor '" + dropped + "' is missing")) << eval.err;
}

}  // namespace
}  // namespace dul
