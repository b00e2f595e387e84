#include "modules/prompt_encoder.h"
#include "core/registry/build_context.h"
#include "modules/prompt_encoder_options.h"

#include <torch/nn/functional.h>
#include <torch/torch.h>

#include "core/runtime/log.h"
#include "modules/provisions.h"
#include "modules/weights.h"

namespace dul {

namespace F = torch::nn::functional;

namespace {

// torchvision's BasicBlock: conv-bn-relu-conv-bn, plus a 1x1 conv-bn downsample when needed.
class BasicBlockImpl : public torch::nn::Module {
 public:
  BasicBlockImpl(int64_t in, int64_t out, int64_t stride) {
    conv1 = register_module(
        "conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 3).stride(stride).padding(1).bias(false)));
    bn1 = register_module("bn1", torch::nn::BatchNorm2d(out));
    conv2 = register_module("conv2", torch::nn::Conv2d(torch::nn::Conv2dOptions(out, out, 3).padding(1).bias(false)));
    bn2 = register_module("bn2", torch::nn::BatchNorm2d(out));
    if (stride != 1 || in != out) {
      downsample =
          torch::nn::Sequential(torch::nn::Conv2d(torch::nn::Conv2dOptions(in, out, 1).stride(stride).bias(false)),
                                torch::nn::BatchNorm2d(out));
      register_module("downsample", downsample);
    }
  }
  torch::Tensor forward(const torch::Tensor& x) {
    torch::Tensor h = F::relu(bn1(conv1(x)));
    h = bn2(conv2(h));
    return F::relu(h + (downsample ? downsample->forward(x) : x));
  }

 private:
  torch::nn::Conv2d conv1{nullptr}, conv2{nullptr};
  torch::nn::BatchNorm2d bn1{nullptr}, bn2{nullptr};
  torch::nn::Sequential downsample{nullptr};
};
TORCH_MODULE(BasicBlock);

}  // namespace

ResNet18Impl::ResNet18Impl(std::vector<int64_t> widths, int64_t classes) : widths_(std::move(widths)) {
  conv1 = register_module(
      "conv1", torch::nn::Conv2d(torch::nn::Conv2dOptions(3, widths_[0], 7).stride(2).padding(3).bias(false)));
  bn1 = register_module("bn1", torch::nn::BatchNorm2d(widths_[0]));
  int64_t prev = widths_[0];
  for (size_t i = 0; i < 4; ++i) {
    torch::nn::Sequential layer(BasicBlock(prev, widths_[i], i == 0 ? 1 : 2), BasicBlock(widths_[i], widths_[i], 1));
    layers_.push_back(register_module("layer" + std::to_string(i + 1), layer));
    prev = widths_[i];
  }
  fc = register_module("fc", torch::nn::Linear(prev, classes));
}

void ResNet18Impl::train(bool on) {
  // A frozen encoder keeps its BatchNorm statistics: always evaluate it.
  torch::nn::Module::train(frozen ? false : on);
}

torch::Tensor ResNet18Impl::stem_and_layers(const torch::Tensor& image) {
  // [-1, 1] -> ImageNet normalisation.
  const auto opts = image.options();
  const torch::Tensor mean = torch::tensor({0.485, 0.456, 0.406}, opts).view({1, 3, 1, 1});
  const torch::Tensor std = torch::tensor({0.229, 0.224, 0.225}, opts).view({1, 3, 1, 1});
  torch::Tensor x = ((image + 1) * 0.5 - mean) / std;
  x = F::relu(bn1(conv1(x)));
  x = F::max_pool2d(x, F::MaxPool2dFuncOptions(3).stride(2).padding(1));
  for (auto& l : layers_) x = l->forward(x);
  return x;
}

PromptFeatures ResNet18Impl::forward(const torch::Tensor& image) {
  const torch::Tensor s = stem_and_layers(image);
  return {s.mean({2, 3}), s};
}

torch::Tensor ResNet18Impl::logits(const torch::Tensor& image) { return fc(stem_and_layers(image).mean({2, 3})); }

namespace {

const Registration<ModuleFamily, PromptEncoderOptions> kPromptEncoder(
    kPromptEncoderSchema,
    [](const PromptEncoderOptions& o, BuildContext& ctx) {
      const bool sd15 = o.preset == Preset::Sd15;
      auto m = std::make_shared<ResNet18Impl>(
          sd15 ? std::vector<int64_t>{64, 128, 256, 512} : std::vector<int64_t>{8, 16, 32, 64}, sd15 ? 1000 : 16);
      if (!o.weights.empty()) load_weights(*m, o.weights);
      set_trainable(*m, o.trainable);
      m->frozen = !o.trainable;
      m->train(false);
      ctx.provide(PromptFeatureWidth{m->feature_dim()});
      return m;
    },
    Wiring::providing_only<PromptFeatureWidth>());

}  // namespace
}  // namespace dul
