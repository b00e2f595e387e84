// The GPU check (scripts/gpu-check.sh): what dul does on CUDA that the CPU suite cannot show.
// Every test runs on $DUL_GPU_CHECK_DEVICE (default cuda) and skips where that device is absent,
// so the ordinary suite skips them all on a CPU machine; DUL_GPU_CHECK_DEVICE=cpu runs the same
// code on the CPU (fp16/bf16 then fall back to fp32, NCCL becomes Gloo), which is how the check
// itself is tested without a GPU. Measured numbers are printed and, with DUL_GPU_CHECK_OUT set,
// appended to that file as JSON lines.
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <string>

#include <torch/cuda.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/torch_compat.h"
#include "core/train/checkpoint.h"
#include "core/train/distributed.h"
#include "experiments/experiment_config.h"
#include "experiments/trainer.h"
#include "modules/component_keys.h"
#include "modules/model.h"
#include "tests/experiments/train_fixture.h"
#include "tests/test_util.h"

namespace dul {
namespace {

std::string check_device() {
  const char* d = std::getenv("DUL_GPU_CHECK_DEVICE");
  return d && *d ? d : "cuda";
}
bool on_cuda() { return check_device().rfind("cuda", 0) == 0; }

#define DUL_REQUIRE_DEVICE()                                                         \
  do {                                                                               \
    if (on_cuda() && !torch::cuda::is_available()) GTEST_SKIP() << "no CUDA device"; \
  } while (0)

void record(const nlohmann::json& j) {
  std::cout << "[gpu-check] " << j.dump() << "\n";
  if (const char* out = std::getenv("DUL_GPU_CHECK_OUT"); out && *out)
    std::ofstream(out, std::ios::app) << j.dump() << "\n";
}

void sync() {
  if (on_cuda()) torch::cuda::synchronize();
}

// Two steps of the tiny preset on the tiny world at one precision; the checkpoint holds the loss
// scaler's state (fp16 scales, bf16 and fp32 keep 1).
// `extra` overrides change the preset and sizes; the second step's time comes from the trainer's
// own record (metrics.jsonl: compute_s; the first step holds cuDNN's algorithm search).
nlohmann::json train_two_steps(const std::string& precision, const std::vector<std::string>& extra = {}) {
  test::TempDir d;
  test::write_text(d.file("train.yaml"), test::tiny_train_config(d.file("runs")));
  std::vector<std::string> overrides = {"run.device=" + check_device(), "train.precision=" + precision,
                                        "train.max_steps=2", "hooks.1.every_steps=2", "hooks.2.every_steps=1"};
  overrides.insert(overrides.end(), extra.begin(), extra.end());
  TrainInvocation inv{d.file("train.yaml"), overrides, "gpu-check", ""};
  const int device = on_cuda() ? 0 : -1;
  if (device >= 0) compat::reset_cuda_peak(device);
  const TrainResult r = run_training(resolve_experiment(d.file("train.yaml"), overrides), inv);
  EXPECT_TRUE(r.completed) << precision;
  EXPECT_EQ(r.state.step, 2) << precision;
  const auto ckpts = list_checkpoints(r.run_dir + "/checkpoints");
  EXPECT_FALSE(ckpts.empty());
  const auto state = nlohmann::json::parse(test::read_text(ckpts.back() + "/state.json"));
  double step_s = -1, loss = 0;
  std::ifstream in(r.run_dir + "/metrics.jsonl");
  for (std::string line; std::getline(in, line);) {
    const auto j = nlohmann::json::parse(line);
    if (j.contains("compute_s")) step_s = j["compute_s"].get<double>(), loss = j["loss"].get<double>();
  }
  EXPECT_GT(step_s, 0.0) << precision << ": no step line in metrics.jsonl";
  EXPECT_TRUE(std::isfinite(loss)) << precision;
  return {{"check", "train_step"},
          {"precision", precision},
          {"device", check_device()},
          {"scaler", state.value("scaler", nlohmann::json())},
          {"step_s", step_s},
          {"loss", loss},
          {"peak_mib", device >= 0 ? compat::cuda_peak_allocated_bytes(device) / 1048576.0 : -1.0}};
}

TEST(GpuCheck, Fp16AndBf16TrainingStepsOfTheTinyPreset) {
  DUL_REQUIRE_DEVICE();
  const auto fp16 = train_two_steps("fp16");
  const double scale = fp16["scaler"].value("scale", 0.0);
  if (on_cuda()) {
    // Dynamic loss scaling is on: 65536 at the start, halved on an overflow, never below 1.
    EXPECT_GE(scale, 1.0);
    EXPECT_LE(scale, 65536.0);
  } else {
    EXPECT_EQ(scale, 1.0);  // no autocast on the CPU: the scaler stays off
  }
  record(fp16);
  const auto bf16 = train_two_steps("bf16");
  EXPECT_EQ(bf16["scaler"].value("scale", 0.0), 1.0);  // bf16 needs no loss scaling
  record(bf16);
}

// The real shapes through the real trainer: the sd15 preset (ControlNet with LoRA, VAE, the
// heads, VGG-16's perceptual loss) at 256 px, batch 2, one step each in fp32, fp16 and bf16
// autocast; step time and the caching allocator's peak.
TEST(GpuCheck, Sd15TrainingStepsAt256InFp32Fp16AndBf16) {
  DUL_REQUIRE_DEVICE();
  const std::vector<std::string> sd15 = {"model.preset=sd15", "data.transform.drone.size=256",
                                         "data.transform.satellite.size=256", "data.transform.prompt.size=256",
                                         "train.loader.batch_size=2"};
  for (const std::string precision : {"fp32", "fp16", "bf16"}) {
    auto j = train_two_steps(precision, sd15);
    j["check"] = "sd15_train_step_256";
    record(j);
  }
}

TEST(GpuCheck, OneRankProcessGroupAllReduces) {
  DUL_REQUIRE_DEVICE();
  DistEnv env;
  env.master_port = 29731;
  Distributed dist(env, on_cuda() ? "nccl" : "gloo", 60.0, /*even_alone=*/true);
  ASSERT_TRUE(dist.active());
  const auto t = torch::arange(6, torch::TensorOptions().dtype(torch::kFloat).device(torch::Device(check_device())));
  const auto s = dist.all_reduce_sum(t.clone());
  EXPECT_TRUE(torch::equal(s.cpu(), t.cpu()));
  dist.barrier();
  record({{"check", "process_group"}, {"backend", on_cuda() ? "nccl" : "gloo"}, {"world", 1}});
}

TEST(GpuCheck, Sd15ControlNetAndHeadsForwardBackwardAt256) {
  DUL_REQUIRE_DEVICE();
  const torch::Device dev(check_device());
  auto cn = std::dynamic_pointer_cast<ControlNetImpl>(build_component_alone("controlnet", Preset::Sd15));
  auto head = std::dynamic_pointer_cast<LatentHeadImpl>(build_component_alone("latent_head", Preset::Sd15));
  auto dec = std::dynamic_pointer_cast<PixelDecoderImpl>(build_component_alone("pixel_decoder", Preset::Sd15));
  cn->to(dev);
  head->to(dev);
  dec->to(dev);
  const auto opt = torch::TensorOptions().device(dev);
  torch::manual_seed(0);
  const auto z = torch::randn({1, 4, 32, 32}, opt), tokens = torch::randn({1, 77, 768}, opt);
  const auto cond = torch::rand({1, 3, 256, 256}, opt), t = torch::tensor({300}, opt.dtype(torch::kLong));
  auto step = [&](bool backward) {
    const ControlNetOutput o = cn->forward(z, t, tokens, cond);
    const auto loss =
        head->forward(o.mid_feature).square().mean() + dec->forward(o.mid_feature, o.down_features).square().mean();
    if (backward) loss.backward();
    sync();
  };
  auto time_it = [&](bool backward, int reps) {
    step(backward);  // warm-up: cuDNN's algorithm choice, the allocator's first blocks
    const int device = on_cuda() ? static_cast<int>(dev.has_index() ? dev.index() : 0) : 0;
    if (on_cuda()) compat::reset_cuda_peak(device);
    const auto t0 = std::chrono::steady_clock::now();
    for (int i = 0; i < reps; ++i) step(backward);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / reps;
    return std::make_pair(s, on_cuda() ? compat::cuda_peak_allocated_bytes(device) : int64_t{-1});
  };
  const int reps = on_cuda() ? 5 : 1;
  std::pair<double, int64_t> fwd;
  {
    torch::NoGradGuard ng;
    fwd = time_it(false, reps);
  }
  const auto fwd_bwd = time_it(true, reps);
  EXPECT_GT(fwd.first, 0.0);
  for (const auto& p : cn->parameters())
    if (p.requires_grad()) ASSERT_TRUE(p.grad().defined());
  record({{"check", "sd15_controlnet_heads_256"},
          {"device", check_device()},
          {"forward_s", fwd.first},
          {"forward_backward_s", fwd_bwd.first},
          {"forward_peak_mib", fwd.second < 0 ? -1.0 : fwd.second / 1048576.0},
          {"forward_backward_peak_mib", fwd_bwd.second < 0 ? -1.0 : fwd_bwd.second / 1048576.0}});
}

// The tiny model's query latent on the CPU and on the device, same weights and inputs. cuDNN's
// TF32 convolutions are turned off for the comparison (they round inputs to 10 mantissa bits);
// the tolerance is then float32 reordering: 1e-4 of the output's largest magnitude.
TEST(GpuCheck, TinyModelForwardAgreesOnCpuAndDevice) {
  DUL_REQUIRE_DEVICE();
  ModelConfig cfg = parse_options<ModelConfig>(parse_yaml("preset: tiny\n", "t.yaml"), "model");
  BuildContext ctx;
  DiffusionUavLoc m(cfg, ctx);
  m->eval();
  torch::manual_seed(3);
  const auto uav = torch::rand({2, 3, 64, 64}) * 2 - 1, prompt = torch::rand({2, 3, 64, 64}) * 2 - 1;
  const auto priors = torch::rand({2, 3, 64, 64}), mask = torch::ones({2, 3});
  torch::NoGradGuard ng;
  const auto ref = m->predict_latent(uav, prompt, priors, mask);
  const torch::Device dev(check_device());
  const bool tf32 = at::globalContext().allowTF32CuDNN();
  at::globalContext().setAllowTF32CuDNN(false);
  m->to(dev);
  const auto got = m->predict_latent(uav.to(dev), prompt.to(dev), priors.to(dev), mask.to(dev)).cpu();
  at::globalContext().setAllowTF32CuDNN(tf32);
  const double max_diff = (got - ref).abs().max().item<double>(), scale = ref.abs().max().item<double>();
  EXPECT_LE(max_diff, 1e-4 * scale) << "max |cpu - " << check_device() << "| = " << max_diff << " of max |cpu| "
                                    << scale;
  record({{"check", "tiny_forward_agreement"},
          {"device", check_device()},
          {"max_abs_diff", max_diff},
          {"max_abs", scale},
          {"tolerance", 1e-4 * scale}});
}

}  // namespace
}  // namespace dul
