// Helpers of the PyPI parity tests (tests/*/pypi_parity_test.cc, scripts/parity.sh): random
// weights, diffusers' config of a ControlNet, the reference's run, and the comparison.
#pragma once

#include <fstream>
#include <map>
#include <string>

#include <gtest/gtest.h>
#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/io/tensor_io.h"
#include "modules/controlnet_options.h"
#include "tests/test_util.h"

namespace dul::parity {

inline std::map<std::string, torch::Tensor> tensor_map(const NamedTensors& named) {
  std::map<std::string, torch::Tensor> out;
  for (const auto& [n, t] : named) out[n] = t;
  return out;
}

// Every floating parameter and buffer that holds one value throughout (zero convs, biases at
// zero, norm scales at one) gets that value plus 0.1 N(0, 1); the rest keep their random
// initialisation. A comparison cannot then pass because both sides multiply by 0 or 1.
inline void randomize(torch::nn::Module& m) {
  torch::NoGradGuard ng;
  auto shake = [](torch::Tensor t) {
    if (!t.is_floating_point() || t.numel() == 0) return;
    if ((t.max() - t.min()).item<double>() == 0.0) t.add_(torch::randn_like(t) * 0.1);
  };
  for (auto& p : m.parameters()) shake(p);
  for (auto& b : m.buffers()) shake(b);
}

// diffusers' ControlNetModel config of ours (the keys its constructor takes).
inline nlohmann::json diffusers_controlnet_config(const ControlNetConfig& c) {
  EXPECT_FALSE(c.query_positions) << "query_positions is not in diffusers";
  nlohmann::json down = nlohmann::json::array();
  for (bool x : c.cross_attention) down.push_back(x ? "CrossAttnDownBlock2D" : "DownBlock2D");
  return {{"in_channels", c.in_channels},
          {"conditioning_channels", c.conditioning_channels},
          {"block_out_channels", c.block_out},
          {"down_block_types", down},
          {"layers_per_block", c.layers_per_block},
          {"conditioning_embedding_out_channels", c.cond_embedding},
          {"cross_attention_dim", c.cross_attention_dim},
          {"attention_head_dim", c.heads},
          {"norm_num_groups", c.groups},
          {"flip_sin_to_cos", true},
          {"freq_shift", 0}};
}

inline void write_json(const std::string& path, const nlohmann::json& j) { std::ofstream(path) << j.dump(2) << "\n"; }

// tests/reference/pypi_parity.py CASE DIR [ARGS...]: the reference's side of a case.
inline int run_case(const std::string& name, const std::string& dir, std::vector<std::string> args = {}) {
  args.insert(args.begin(), {name, dir});
  return test::run_reference("pypi_parity.py", args);
}

// max |ours - ref| / max |ref| below tol (0: bit-equal values); prints both errors either way,
// which is what scripts/parity.sh reports.
inline void compare(const std::string& name, const torch::Tensor& ours, const torch::Tensor& ref, double tol) {
  ASSERT_EQ(ours.sizes(), ref.sizes()) << name;
  const torch::Tensor a = ours.to(torch::kFloat64), b = ref.to(torch::kFloat64);
  const double scale = std::max(1e-30, b.abs().max().item<double>());
  const double max_err = (a - b).abs().max().item<double>(), rel = max_err / scale;
  std::printf("parity %-48s max|ref| %.4g  max err %.3g  rel %.3g  (tol %.0e)\n", name.c_str(), scale, max_err, rel,
              tol);
  if (tol == 0.0)
    EXPECT_EQ(max_err, 0.0) << name;
  else
    EXPECT_LT(rel, tol) << name;
}

}  // namespace dul::parity
