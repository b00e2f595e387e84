// Where the gradient goes: the L2 norm of the gradients of each part of the model, for the
// training log (`train.log_grad_norms`). Diagnostics of what trains (docs/demo-findings.md):
// a part whose gradient is orders of magnitude below the others learns next to nothing.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include <torch/torch.h>

namespace dul {

// The group a parameter's name falls in: its model slot (`projector`, `latent_head`, ...), with
// the ControlNet split into its cross-attention (the prompt's way in), its condition embedding
// (the priors' way in, through g_theta) and the rest.
std::string grad_norm_group(const std::string& parameter_name);

// (group, L2 norm of the gradients) for every group with a defined gradient, in name order.
std::vector<std::pair<std::string, double>> gradient_norms(const torch::nn::Module& model);

}  // namespace dul
