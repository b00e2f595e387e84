// What the checkpoint and bundle checksums (core/io/tensor_checksums.h) cost: checksum64 over the
// sd15 ControlNet's weights (the largest trainable set: trained in full, as the demo trains its
// tiny one) beside the two baselines it rides with, measured in the same process: copying the
// same bytes (memory speed) and writing them as safetensors (what a checkpoint does anyway).
// A checkpoint hashes the weights and Adam's two moments (3x these bytes); a load hashes them once more.
#include <cstring>
#include <filesystem>
#include <vector>

#include <fmt/format.h>
#include <torch/torch.h>

#include "bench/bench_util.h"
#include "core/io/checksum.h"
#include "core/io/tensor_io.h"
#include "modules/component_keys.h"

using namespace dul;

int main() {
  bench::setup_threads();
  auto cn = build_component_alone("controlnet", Preset::Sd15);
  NamedTensors weights;
  size_t bytes = 0;
  for (const auto& item : cn->named_parameters()) {
    weights.emplace_back(item.key(), item.value().detach().contiguous());
    bytes += static_cast<size_t>(item.value().numel()) * sizeof(float);
  }
  fmt::print("sd15 ControlNet: {} tensors, {:.2f} GB of fp32 weights\n", weights.size(),
             static_cast<double>(bytes) / 1e9);
  std::vector<char> copy(bytes);
  const auto tcopy = bench::measure(
      [&] {
        size_t at = 0;
        for (const auto& [n, t] : weights) {
          const size_t nb = static_cast<size_t>(t.numel()) * sizeof(float);
          std::memcpy(copy.data() + at, t.data_ptr(), nb);
          at += nb;
        }
      },
      2.0, 3);
  bench::report("baseline: copy the weights (memcpy)", tcopy, nullptr,
                fmt::format("{:.1f} GB/s", static_cast<double>(bytes) / tcopy.median_s / 1e9));
  const std::string file = (std::filesystem::temp_directory_path() / "dul_checksum_bench.safetensors").string();
  const auto tsave = bench::measure([&] { save_safetensors(file, weights, {}); }, 2.0, 2);
  bench::report("baseline: save them as safetensors", tsave, &tcopy);
  uint64_t sink = 0;
  const auto tsum = bench::measure(
      [&] {
        for (const auto& [n, t] : weights)
          sink ^= checksum64(t.data_ptr(), static_cast<size_t>(t.numel()) * sizeof(float));
      },
      2.0, 3);
  bench::report("checksum64 of every tensor", tsum, &tcopy,
                fmt::format("{:.1f} GB/s; {:.0f}% of the save's time", static_cast<double>(bytes) / tsum.median_s / 1e9,
                            100.0 * tsum.median_s / tsave.median_s));
  std::filesystem::remove(file);
  return sink == 42 ? 1 : 0;  // keeps the sums from being optimised away
}
