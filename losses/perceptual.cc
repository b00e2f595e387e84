// perceptual: sum over the configured taps l of w_l * mean |phi_l(pred) - phi_l(target)|, phi the
// frozen VGG-16 feature extractor (torchvision layout, see losses/perceptual.h).
#include "losses/perceptual.h"
#include "core/registry/build_context.h"
#include "losses/perceptual_options.h"

#include <algorithm>
#include <map>

#include <fmt/format.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/io/safetensors.h"
#include "core/io/tensor_io.h"
#include "core/runtime/log.h"

namespace dul {
namespace {

// torchvision's vgg16 "D" configuration: the widths of its blocks (the conv counts: kVgg16Convs).
constexpr int kWidth[5] = {64, 128, 256, 512, 512};

// A key of the weights file without its wrapper prefixes ("module.vgg.features.0.weight" ->
// "features.0.weight").
std::string strip_prefixes(std::string key) {
  for (bool again = true; again;) {
    again = false;
    for (const char* p : {"module.", "vgg."}) {
      const std::string pre(p);
      if (key.compare(0, pre.size(), pre) == 0) {
        key = key.substr(pre.size());
        again = true;
      }
    }
  }
  return key;
}

}  // namespace

int PerceptualLoss::layer_index(const std::string& name) {
  auto it = vgg16_tap_table().find(name);
  if (it == vgg16_tap_table().end()) throw Error("unknown VGG-16 layer '" + name + "' (use convX_Y, reluX_Y or poolX)");
  return it->second;
}

PerceptualLoss::PerceptualLoss(const PerceptualOptions& o) : o_(o) {
  if (o_.layer_weights.empty()) o_.layer_weights.assign(o_.layers.size(), 1.0);
  int deepest = 0;
  for (const auto& l : o_.layers) {
    taps_.push_back(layer_index(l));
    deepest = std::max(deepest, taps_.back());
  }
  // torchvision's modules in torchvision's order (so the names match), up to the deepest tap.
  features_ = register_module("features", torch::nn::Sequential());
  auto done = [&] { return static_cast<int>(features_->size()) > deepest; };
  int in = 3;
  for (int b = 0; b < 5 && !done(); ++b) {
    for (int k = 0; k < kVgg16Convs[b] && !done(); ++k) {
      features_->push_back(torch::nn::Conv2d(torch::nn::Conv2dOptions(in, kWidth[b], 3).padding(1)));
      in = kWidth[b];
      if (!done()) features_->push_back(torch::nn::ReLU());
    }
    if (!done()) features_->push_back(torch::nn::MaxPool2d(torch::nn::MaxPool2dOptions(2).stride(2)));
  }
  for (auto& p : parameters()) p.set_requires_grad(false);
  eval();
  if (o_.weights.empty()) {
    spdlog::warn(
        "perceptual: no `weights` given, so VGG-16 has random weights; the loss is then not a "
        "perceptual metric (convert torchvision's vgg16 ImageNet weights to safetensors, see docs/losses.md)");
  } else {
    load_weights(o_.weights);
  }
}

void PerceptualLoss::load_weights(const std::string& path) {
  const auto file = SafetensorsFile::open(path);
  std::map<std::string, const TensorInfo*> by_name;  // stripped name -> tensor
  for (const auto& t : file.tensors()) {
    const std::string key = strip_prefixes(t.name);
    if (key.compare(0, 9, "features.") != 0) continue;
    auto [it, fresh] = by_name.emplace(key, &t);
    if (!fresh) throw FormatError(path + ": tensors '" + it->second->name + "' and '" + t.name + "' both name " + key);
  }
  torch::NoGradGuard no_grad;
  for (auto& kv : features_->named_parameters()) {
    const std::string key = "features." + kv.key();
    auto it = by_name.find(key);
    if (it == by_name.end())
      throw FormatError(path + ": lacks tensor '" + key + "' " + shape_string(kv.value().sizes()) +
                        " of VGG-16 (also looked for it under a 'module.' or 'vgg.' prefix)");
    const TensorInfo& info = *it->second;
    if (info.shape != kv.value().sizes().vec())
      throw FormatError(path + ": tensor '" + info.name + "' has shape " + shape_string(info.shape) + ", expected " +
                        shape_string(kv.value().sizes()) + " for VGG-16's " + key);
    const auto t = read_tensor(file, info);
    if (!t.is_floating_point())
      throw FormatError(path + ": tensor '" + info.name + "' has dtype " + dtype_name(info.dtype) +
                        ", expected a float type");
    kv.value().copy_(t.to(kv.value().scalar_type()));
  }
}

std::vector<torch::Tensor> PerceptualLoss::features(const torch::Tensor& x) {
  TORCH_CHECK(x.dim() == 4 && x.size(1) == 3, "perceptual: expected [B, 3, H, W], got ", x.sizes());
  const torch::Tensor w0 = features_->parameters().front();
  if (w0.device() != x.device()) features_->to(x.device());  // the frozen net follows the input
  torch::Tensor h = x.to(w0.scalar_type());
  if (o_.imagenet_normalize) {
    const auto mean = torch::tensor({0.485, 0.456, 0.406}, h.options()).view({1, 3, 1, 1});
    const auto std = torch::tensor({0.229, 0.224, 0.225}, h.options()).view({1, 3, 1, 1});
    h = ((h + 1) * 0.5 - mean) / std;
  }
  std::vector<torch::Tensor> by_index(features_->size());
  size_t i = 0;
  for (auto& m : *features_) by_index[i++] = h = m.forward(h);
  std::vector<torch::Tensor> out;
  out.reserve(taps_.size());
  for (int t : taps_) out.push_back(by_index[static_cast<size_t>(t)]);
  return out;
}

torch::Tensor PerceptualLoss::forward(const LossInputs& in, LogValues& log) {
  check_image_pair(in, "perceptual", 3);
  const auto fp = features(in.pred_image);
  std::vector<torch::Tensor> ft;
  if (in.target_image.requires_grad()) {
    ft = features(in.target_image);
  } else {
    torch::NoGradGuard no_grad;
    ft = features(in.target_image);
  }
  torch::Tensor total = torch::zeros({}, fp[0].options());
  for (size_t l = 0; l < fp.size(); ++l) {
    auto d = (fp[l] - ft[l]).abs().mean();
    total = total + o_.layer_weights[l] * d;
    log.emplace_back("perceptual/" + o_.layers[l], d.item<double>());
  }
  return total;
}

namespace {

const Registration<LossFamily, PerceptualOptions> kPerceptual(kPerceptualSchema,
                                                              [](const PerceptualOptions& o, BuildContext& ctx) {
                                                                auto l = std::make_shared<PerceptualLoss>(o);
                                                                l->weight = o.weight;
                                                                l->to(torch::Device(ctx.device));
                                                                return l;
                                                              });

}  // namespace
}  // namespace dul
