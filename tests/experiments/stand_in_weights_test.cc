// The VAE stand-in: it learns to reconstruct the training images, writes a file the model loads
// as model.vae.weights with its own scaling factor, and is reused or retrained by its settings.
#include <gtest/gtest.h>

#include <signal.h>

#include <torch/torch.h>

#include <filesystem>
#include <map>

#include "core/error.h"
#include "core/io/tensor_io.h"
#include "core/train/signals.h"
#include "experiments/inference.h"
#include "experiments/stand_in_weights.h"
#include "experiments/synthetic_data.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace fs = std::filesystem;

namespace dul {
namespace {

ExperimentConfig stand_in_config(const test::TempDir& d, const std::vector<std::string>& overrides) {
  test::write_text(d.file("t.yaml"), test::tiny_train_config(d.file("runs")));
  return resolve_experiment(d.file("t.yaml"), overrides).config;
}

TEST(VaePretrain, LearnsToReconstructAndTheModelLoadsIt) {
  test::TempDir d;
  const std::vector<std::string> on = {"vae_pretrain.steps=40", "vae_pretrain.batch_size=8",
                                       "vae_pretrain.scale_samples=16"};
  const ExperimentConfig cfg = stand_in_config(d, on);
  const VaePretrainResult r = pretrain_vae(cfg, cfg.vae_pretrain, d.file("vae"));
  EXPECT_FALSE(r.reused);
  EXPECT_LT(r.l1_last, 0.8 * r.l1_first);
  EXPECT_GT(r.scaling_factor, 0.0);

  // The overrides point a config at it; the built model carries exactly its tensors.
  const std::vector<std::string> ov = synthetic_vae_overrides(cfg, d.file("vae"));
  ASSERT_EQ(ov.size(), 2u);
  EXPECT_EQ(ov[0], "model.vae.weights=" + r.weights);
  std::vector<std::string> with_ov = on;
  with_ov.insert(with_ov.end(), ov.begin(), ov.end());
  const ExperimentConfig with = stand_in_config(d, with_ov);
  DiffusionUavLoc m = build_model(with, torch::kCPU);
  EXPECT_NEAR(m->vae->config().scaling_factor, r.scaling_factor, 1e-5 * r.scaling_factor);
  for (const auto& [name, t] : load_safetensors(r.weights))
    EXPECT_TRUE(torch::equal(m->vae->named_parameters(true).contains(name) ? m->vae->named_parameters(true)[name]
                                                                           : m->vae->named_buffers(true)[name],
                             t))
        << name;

  // Same settings: reused. Other settings: trained again.
  EXPECT_TRUE(pretrain_vae(cfg, cfg.vae_pretrain, d.file("vae")).reused);
  const ExperimentConfig other =
      stand_in_config(d, {"vae_pretrain.steps=2", "vae_pretrain.batch_size=2", "vae_pretrain.scale_samples=2"});
  EXPECT_FALSE(pretrain_vae(other, other.vae_pretrain, d.file("vae")).reused);
  // Off, or VAE weights of the config's own: no stand-in.
  EXPECT_TRUE(synthetic_vae_overrides(stand_in_config(d, {}), d.file("vae")).empty());
  EXPECT_TRUE(synthetic_vae_overrides(with, d.file("vae")).empty());
}

// The prompt encoder's stand-in learns the VAE's latent of its input, and the model loads it.
TEST(PromptEncoderPretrain, LearnsTheLatentOfItsInputAndTheModelLoadsIt) {
  test::TempDir d;
  std::vector<std::string> ov = {"vae_pretrain.steps=10", "vae_pretrain.batch_size=4", "vae_pretrain.scale_samples=8"};
  const std::vector<std::string> vae = synthetic_vae_overrides(stand_in_config(d, ov), d.file("vae"));
  ov.insert(ov.end(), vae.begin(), vae.end());
  ov.insert(ov.end(), {"prompt_encoder_pretrain.steps=60", "prompt_encoder_pretrain.batch_size=8"});
  const ExperimentConfig cfg = stand_in_config(d, ov);
  const PromptEncoderPretrainResult r = pretrain_prompt_encoder(cfg, cfg.prompt_encoder_pretrain, d.file("enc"));
  EXPECT_FALSE(r.reused);
  EXPECT_LT(r.mse_last, 0.7 * r.mse_first);
  // Its held-out check ran on the evaluation places' prompts.
  EXPECT_GT(r.heldout_places, 0);
  EXPECT_GT(r.heldout_mse, 0.0);
  EXPECT_GE(r.heldout_r1, 0.0);
  EXPECT_LE(r.heldout_r1, 100.0);
  const std::vector<std::string> enc = synthetic_prompt_encoder_overrides(cfg, d.file("enc"));
  ASSERT_EQ(enc, std::vector<std::string>{"model.prompt_encoder.weights=" + r.weights});
  ov.insert(ov.end(), enc.begin(), enc.end());
  DiffusionUavLoc m = build_model(stand_in_config(d, ov), torch::kCPU);
  for (const auto& [name, t] : load_safetensors(r.weights)) {
    const auto params = m->prompt_encoder->named_parameters(true);
    const auto buffers = m->prompt_encoder->named_buffers(true);
    EXPECT_TRUE(torch::equal(params.contains(name) ? params[name] : buffers[name], t)) << name;
  }
  EXPECT_TRUE(pretrain_prompt_encoder(cfg, cfg.prompt_encoder_pretrain, d.file("enc")).reused);
  // The prompts at another size: trained again (the same settings otherwise).
  ov.push_back("data.transform.prompt.size=128");
  EXPECT_FALSE(pretrain_prompt_encoder(stand_in_config(d, ov), cfg.prompt_encoder_pretrain, d.file("enc")).reused);
  // With the UAV images as well: trained again, on more images.
  ov.pop_back();
  ov.push_back("prompt_encoder_pretrain.uav_images=true");
  const ExperimentConfig with_uav = stand_in_config(d, ov);
  EXPECT_FALSE(pretrain_prompt_encoder(with_uav, with_uav.prompt_encoder_pretrain, d.file("enc")).reused);
}

// Both stand-ins train on the generic loop: a pre-training stopped by a signal keeps its
// checkpoint, and the same call resumes from it to the weights of an uninterrupted run.
void expect_same_file(const std::string& a, const std::string& b) {
  std::map<std::string, torch::Tensor> want;
  for (const auto& [n, t] : load_safetensors(a)) want[n] = t;
  const NamedTensors got = load_safetensors(b);
  ASSERT_EQ(got.size(), want.size());
  for (const auto& [n, t] : got) EXPECT_TRUE(torch::equal(t, want.at(n))) << b << ": " << n;
}

// A stop request pending when the loop starts: it stops after its first step, saves and throws.
template <class F>
void interrupted(F&& run) {
  install_stop_handlers();
  ::raise(SIGTERM);
  EXPECT_THROW(run(), Error);
  clear_stop_request();
}

TEST(StandIns, AnInterruptedPreTrainingResumesBitForBit) {
  test::TempDir d;
  std::vector<std::string> ov = {"vae_pretrain.steps=6", "vae_pretrain.batch_size=4", "vae_pretrain.scale_samples=8",
                                 "prompt_encoder_pretrain.steps=6", "prompt_encoder_pretrain.batch_size=4"};
  const ExperimentConfig cfg = stand_in_config(d, ov);
  torch::manual_seed(0);
  const VaePretrainResult whole = pretrain_vae(cfg, cfg.vae_pretrain, d.file("whole"));
  torch::manual_seed(0);
  interrupted([&] { pretrain_vae(cfg, cfg.vae_pretrain, d.file("parts")); });
  EXPECT_FALSE(fs::exists(d.file("parts/vae.json")));
  const VaePretrainResult resumed = pretrain_vae(cfg, cfg.vae_pretrain, d.file("parts"));
  EXPECT_FALSE(resumed.reused);
  EXPECT_EQ(resumed.scaling_factor, whole.scaling_factor);
  EXPECT_EQ(resumed.l1_first, whole.l1_first);
  EXPECT_EQ(resumed.l1_last, whole.l1_last);
  expect_same_file(whole.weights, resumed.weights);

  const std::vector<std::string> vae = synthetic_vae_overrides(cfg, d.file("whole"));
  ov.insert(ov.end(), vae.begin(), vae.end());
  const ExperimentConfig pe = stand_in_config(d, ov);
  torch::manual_seed(0);
  const PromptEncoderPretrainResult enc = pretrain_prompt_encoder(pe, pe.prompt_encoder_pretrain, d.file("enc_whole"));
  torch::manual_seed(0);
  interrupted([&] { pretrain_prompt_encoder(pe, pe.prompt_encoder_pretrain, d.file("enc_parts")); });
  const PromptEncoderPretrainResult enc_resumed =
      pretrain_prompt_encoder(pe, pe.prompt_encoder_pretrain, d.file("enc_parts"));
  EXPECT_EQ(enc_resumed.mse_last, enc.mse_last);
  EXPECT_EQ(enc_resumed.heldout_r1, enc.heldout_r1);
  expect_same_file(enc.weights, enc_resumed.weights);
  expect_same_file(enc.probe, enc_resumed.probe);
  // The runs live beside the files, with the loop's logs.
  EXPECT_TRUE(fs::exists(d.file("parts/vae-training/metrics.jsonl")));
  EXPECT_TRUE(fs::is_directory(d.file("enc_parts/prompt_encoder-training/tensorboard")));
}

}  // namespace
}  // namespace dul
