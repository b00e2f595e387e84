#include "experiments/grad_norms.h"

#include <cmath>
#include <map>

namespace dul {

std::string grad_norm_group(const std::string& name) {
  const std::string slot = name.substr(0, name.find('.'));
  if (slot != "controlnet") return slot;
  if (name.find(".attn2.") != std::string::npos) return "controlnet.cross_attention";
  if (name.find("controlnet_cond_embedding") != std::string::npos) return "controlnet.cond_embedding";
  return "controlnet.other";
}

std::vector<std::pair<std::string, double>> gradient_norms(const torch::nn::Module& model) {
  std::map<std::string, double> squares;
  for (const auto& p : model.named_parameters()) {
    const torch::Tensor& g = p.value().grad();
    if (!g.defined()) continue;
    squares[grad_norm_group(p.key())] += g.detach().to(torch::kDouble).pow(2).sum().item<double>();
  }
  std::vector<std::pair<std::string, double>> out;
  for (const auto& [group, sq] : squares) out.emplace_back(group, std::sqrt(sq));
  return out;
}

}  // namespace dul
