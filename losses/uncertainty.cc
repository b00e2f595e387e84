// uncertainty: combines the other terms with learned homoscedastic-uncertainty weights
// (Kendall, Gal and Cipolla 2018):
//
//   L = sum_i exp(-s_i) * L_i + s_i,     s_i = log sigma_i^2, one learnable scalar per term
//
// so d L / d s_i = 1 - exp(-s_i) L_i: s_i settles at log L_i. The parameters are named
// `s_<term>`. The trainer calls declare_terms() with the other terms' names before it builds
// its optimizer; a term first seen by combine() gets its s lazily (with a warning when terms
// were declared, since an optimizer built before then does not hold it). The terms' own
// `weight` keys are not used under this combiner, except by the terms that `terms` leaves out:
// those the trainer adds as weight x value (the paper's Eq. 19 weighs exactly perceptual, wavelet
// and mask; the paper has no latent term, and configs/paper.yaml adds one at a fixed weight).
#include <algorithm>
#include <map>
#include "core/registry/build_context.h"
#include "losses/uncertainty_options.h"

#include <spdlog/spdlog.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/io/tensor_io.h"
#include "losses/loss.h"

namespace dul {
namespace {

class UncertaintyLoss final : public Loss {
 public:
  UncertaintyLoss(const UncertaintyOptions& o, c10::Device device) : o_(o), device_(device) {}

  bool is_combiner() const override { return true; }

  void declare_terms(const std::vector<std::string>& names) override {
    for (const auto& t : o_.terms)
      if (std::find(names.begin(), names.end(), t) == names.end()) {
        std::string enabled;
        for (const auto& n : names) enabled += (enabled.empty() ? "" : ", ") + n;
        throw ConfigError("losses.uncertainty.terms: '" + t + "' is not an enabled loss term (enabled: " + enabled +
                          ")");
      }
    for (const auto& n : names)
      if (weighs(n)) s(n, device_);
    declared_ = true;
  }

  bool weighs(const std::string& term) const override {
    return o_.terms.empty() || std::find(o_.terms.begin(), o_.terms.end(), term) != o_.terms.end();
  }

  // A combiner is no term of its own: it contributes nothing (the trainer calls combine()).
  torch::Tensor forward(const LossInputs& in, LogValues&) override {
    for (const auto* t : {&in.pred_latent, &in.pred_image, &in.target_latent, &in.target_image})
      if (t->defined()) return torch::zeros({}, t->options());
    return torch::zeros({});
  }

  torch::Tensor combine(const std::vector<std::pair<std::string, torch::Tensor>>& terms, LogValues& log) override {
    if (terms.empty()) throw Error("loss 'uncertainty' has no terms to combine");
    torch::Tensor total;
    for (const auto& [name, value] : terms) {
      if (!value.defined() || value.numel() != 1)
        throw Error("loss 'uncertainty': term '" + name + "' must be a scalar, got " +
                    (value.defined() ? shape_string(value.sizes()) : std::string("nothing")));
      const auto si = s(name, value.device()).to(value.device(), value.scalar_type());
      const auto w = torch::exp(-si);
      auto part = w * value.reshape({}) + si;
      total = total.defined() ? total + part : part;
      log.emplace_back("uncertainty/" + name, value.item<double>());
      log.emplace_back("uncertainty/s_" + name, si.item<double>());
      log.emplace_back("uncertainty/w_" + name, w.item<double>());
    }
    return total;
  }

 private:
  torch::Tensor& s(const std::string& name, c10::Device device) {
    auto it = s_.find(name);
    if (it != s_.end()) return it->second;
    if (name.empty() || name.find('.') != std::string::npos)
      throw Error("loss 'uncertainty': term name '" + name + "' cannot name a parameter (empty or with '.')");
    if (declared_)
      spdlog::warn(
          "uncertainty: term '{}' was not declared; s_{} is created now and an optimizer built earlier "
          "does not train it",
          name, name);
    auto p = register_parameter("s_" + name, torch::full({}, o_.init_s, torch::TensorOptions().device(device)));
    return s_.emplace(name, p).first->second;
  }

  UncertaintyOptions o_;
  c10::Device device_;
  bool declared_ = false;
  std::map<std::string, torch::Tensor> s_;
};

const Registration<LossFamily, UncertaintyOptions> kUncertainty(kUncertaintySchema, [](const UncertaintyOptions& o,
                                                                                       BuildContext& ctx) {
  auto l = std::make_shared<UncertaintyLoss>(o, torch::Device(ctx.device));
  l->weight = o.weight;
  return l;
});

}  // namespace
}  // namespace dul
