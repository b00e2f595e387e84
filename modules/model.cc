#include "modules/model.h"

#include <functional>
#include <set>
#include <string>
#include <vector>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include "core/error.h"
#include "core/registry/build_context.h"

namespace dul {

namespace {

// The model's preset for a component that sets none itself, where its plugin takes one.
ComponentConfig with_preset(const ComponentConfig& c, Preset p) {
  ComponentConfig out = c;
  if (out.enabled() && !out.options.find("preset") && takes_preset(c.type))
    out.options.set("preset", Field<Preset>::write(p));
  return out;
}

// The slot's plugin, checked to fill the slot's role.
template <class Role>
std::shared_ptr<Role> build_role(const ComponentConfig& c, Preset p, BuildContext& ctx, const char* slot) {
  auto m = std::dynamic_pointer_cast<Role>(build_component<ModuleFamily>(with_preset(c, p), ctx));
  if (!m) throw ConfigError(c.options.loc().str() + ": model." + slot + ": type '" + c.type + "' is not a " + slot);
  return m;
}

struct Slot {
  const char* name;
  const ComponentConfig* config;
  std::function<void()> build;
};

// The slots in an order where each plugin comes after those that provide what it needs (their
// Wiring, core/registry/build_context.h); otherwise in the order given. Nothing here knows which slot
// provides what: a ControlNet plugin that needed the VAE's shape would move after it.
std::vector<Slot*> build_order(std::vector<Slot>& slots) {
  const auto& registry = Registry<ModuleFamily>::instance();
  auto wiring = [&](const Slot& s) -> const Wiring& {
    return registry.get(s.config->type, s.config->options.loc().str()).wiring;
  };
  std::vector<Slot*> order, left;
  for (Slot& s : slots) left.push_back(&s);
  while (!left.empty()) {
    bool placed = false;
    for (size_t i = 0; i < left.size() && !placed; ++i) {
      // Ready when no slot still waiting provides one of its needs.
      bool ready = true;
      for (const ProvisionId& need : wiring(*left[i]).needs)
        for (Slot* other : left)
          if (other != left[i])
            for (const ProvisionId& p : wiring(*other).provides) ready = ready && p.type != need.type;
      if (ready) {
        order.push_back(left[i]);
        left.erase(left.begin() + static_cast<std::ptrdiff_t>(i));
        placed = true;
      }
    }
    if (!placed) {
      std::string names;
      for (const Slot* s : left) names += (names.empty() ? "" : ", ") + std::string("model.") + s->name;
      throw ConfigError("model: " + names + " need what each other provides (their plugins' Wiring)");
    }
  }
  return order;
}

}  // namespace

DiffusionUavLocImpl::DiffusionUavLocImpl(const ModelConfig& cfg, BuildContext& ctx) : cfg_(cfg) {
  const Preset p = cfg.preset;
  std::vector<Slot> slots;
  slots.push_back(
      {"vae", &cfg.vae, [&] { vae = register_module("vae", build_role<VaeRole>(cfg.vae, p, ctx, "vae")); }});
  slots.push_back({"controlnet", &cfg.controlnet, [&] {
                     controlnet = register_module("controlnet",
                                                  build_role<ControlNetRole>(cfg.controlnet, p, ctx, "controlnet"));
                   }});
  if (cfg.lora.enabled())
    slots.push_back({"lora", &cfg.lora, [&] { lora = build_role<LoraRole>(cfg.lora, p, ctx, "lora"); }});
  if (cfg.text_prompt.enabled()) {
    slots.push_back({"text_prompt", &cfg.text_prompt, [&] {
                       text_prompt = register_module(
                           "text_prompt", build_role<TextPromptRole>(cfg.text_prompt, p, ctx, "text_prompt"));
                     }});
  } else {
    slots.push_back({"prompt_encoder", &cfg.prompt_encoder, [&] {
                       prompt_encoder =
                           register_module("prompt_encoder",
                                           build_role<PromptEncoderRole>(cfg.prompt_encoder, p, ctx, "prompt_encoder"));
                     }});
    slots.push_back({"projector", &cfg.projector, [&] {
                       projector =
                           register_module("projector", build_role<ProjectorRole>(cfg.projector, p, ctx, "projector"));
                     }});
    if (cfg.prompt_cache_mb > 0) prompt_cache_ = std::make_shared<PromptFeatureCache>(cfg.prompt_cache_mb << 20);
  }
  slots.push_back({"cond_encoder", &cfg.cond_encoder, [&] {
                     cond_encoder = register_module(
                         "cond_encoder", build_role<CondEncoderRole>(cfg.cond_encoder, p, ctx, "cond_encoder"));
                   }});
  slots.push_back({"latent_head", &cfg.latent_head, [&] {
                     latent_head = register_module("latent_head",
                                                   build_role<LatentHeadRole>(cfg.latent_head, p, ctx, "latent_head"));
                   }});
  if (cfg.pixel_decoder.enabled())
    slots.push_back({"pixel_decoder", &cfg.pixel_decoder, [&] {
                       pixel_decoder = register_module(
                           "pixel_decoder", build_role<PixelDecoderRole>(cfg.pixel_decoder, p, ctx, "pixel_decoder"));
                     }});
  slots.push_back({"noise", &cfg.noise, [&] {
                     noise = register_module("noise", build_role<NoiseScheduleRole>(cfg.noise, p, ctx, "noise"));
                   }});
  for (Slot* s : build_order(slots)) s->build();
  const int64_t token_dim = text_prompt ? text_prompt->dim() : projector->dim();
  if (token_dim != controlnet->config().cross_attention_dim)
    throw ConfigError(std::string("model: ") + (text_prompt ? "text_prompt" : "projector") + ".dim (" +
                      std::to_string(token_dim) + ") differs from the ControlNet's cross_attention_dim (" +
                      std::to_string(controlnet->config().cross_attention_dim) + ")");
}

torch::Tensor DiffusionUavLocImpl::tokens(const torch::Tensor& prompt) {
  if (!prompt.defined()) throw Error("model: the batch has no visual prompt (set the dataset's prompts_root)");
  if (text_prompt) return text_prompt->forward(prompt);
  if (prompt_cache_ && prompt_encoder->frozen && prompt.device().is_cpu())
    return projector->forward(prompt_cache_->features(prompt, [this](const torch::Tensor& x) {
      torch::NoGradGuard ng;
      return prompt_encoder->forward(x);
    }));
  return projector->forward(prompt_encoder->forward(prompt));
}

void DiffusionUavLocImpl::clear_prompt_cache() {
  if (prompt_cache_) prompt_cache_->clear();
}

TrainOutputs DiffusionUavLocImpl::forward_train(const torch::Tensor& uav, const torch::Tensor& prompt,
                                                const torch::Tensor& priors, const torch::Tensor& prior_mask,
                                                const torch::Tensor& satellite,
                                                const std::vector<uint64_t>& sample_seeds) {
  TrainOutputs out;
  const int64_t B = uav.size(0);
  if (static_cast<int64_t>(sample_seeds.size()) != B) throw Error("forward_train: one seed per sample is needed");
  const double sf = vae->config().scaling_factor;
  torch::Tensor z0, target;
  std::vector<torch::Tensor> eps, post_eps, ts;
  for (int64_t i = 0; i < B; ++i) {
    auto gen = at::detail::createCPUGenerator(sample_seeds[static_cast<size_t>(i)]);
    ts.push_back(noise->sample_t(1, gen));
  }
  {
    torch::NoGradGuard ng;  // the VAE is frozen: no graph through it
    const Posterior post = vae->encode(uav);
    z0 = post.mean;
    std::vector<torch::Tensor> draws;
    for (int64_t i = 0; i < B; ++i) {
      auto gen = at::detail::createCPUGenerator(sample_seeds[static_cast<size_t>(i)] ^ 0x9e3779b97f4a7c15ULL);
      draws.push_back(at::randn(z0.sizes().slice(1), gen, z0.options().device(torch::kCPU)));
      post_eps.push_back(at::randn(z0.sizes().slice(1), gen, z0.options().device(torch::kCPU)));
    }
    if (cfg_.sample_posterior) z0 = z0 + torch::exp(0.5 * post.logvar) * torch::stack(post_eps).to(z0.device());
    z0 = z0 * sf;
    eps.push_back(torch::stack(draws).to(z0.device()));
    target = vae->encode(satellite).mean * sf;
  }
  out.t = torch::cat(ts).to(uav.device());
  const torch::Tensor z_t = noise->add_noise(z0, eps.front(), out.t);
  const ControlNetOutput f = controlnet->forward(z_t, out.t, tokens(prompt), cond_encoder->forward(priors, prior_mask));
  out.pred_latent = latent_head->forward(f.mid_feature);
  out.target_latent = target;
  if (pixel_decoder) out.pred_image = pixel_decoder->forward(f.mid_feature, f.down_features);
  return out;
}

torch::Tensor DiffusionUavLocImpl::predict_latent(const torch::Tensor& uav, const torch::Tensor& prompt,
                                                  const torch::Tensor& priors, const torch::Tensor& prior_mask,
                                                  int64_t t) {
  const int64_t step = t >= 0 ? t : noise->options().t_star;
  const torch::Tensor z0 = vae->encode(uav).mean * vae->config().scaling_factor;
  torch::Tensor eps;
  if (cfg_.inference_noise == InferenceNoise::Zero) {
    eps = torch::zeros_like(z0);
  } else {
    // One noise tensor for every query, the same across runs and batch sizes.
    auto gen = at::detail::createCPUGenerator(static_cast<uint64_t>(cfg_.noise_seed));
    eps = at::randn(z0.sizes().slice(1), gen, z0.options().device(torch::kCPU))
              .to(z0.device())
              .unsqueeze(0)
              .expand_as(z0);
  }
  const torch::Tensor tt =
      torch::full({uav.size(0)}, step, torch::TensorOptions().dtype(torch::kLong).device(uav.device()));
  const ControlNetOutput f = controlnet->forward(noise->add_noise(z0, eps, tt), tt, tokens(prompt),
                                                 cond_encoder->forward(priors, prior_mask), ControlNetPass::MidOnly);
  return latent_head->forward(f.mid_feature);
}

torch::Tensor DiffusionUavLocImpl::uav_response(const torch::Tensor& uav, const torch::Tensor& prompt,
                                                const torch::Tensor& priors, const torch::Tensor& prior_mask,
                                                int64_t t) {
  const int64_t step = t >= 0 ? t : noise->options().t_star;
  const torch::Tensor z0 = vae->encode(uav).mean * vae->config().scaling_factor;
  const torch::Tensor tt =
      torch::full({uav.size(0)}, step, torch::TensorOptions().dtype(torch::kLong).device(uav.device()));
  const ControlNetOutput f = controlnet->forward(noise->add_noise(z0, torch::zeros_like(z0), tt), tt, tokens(prompt),
                                                 cond_encoder->forward(priors, prior_mask));
  return f.down_features.front().abs().mean(1);
}

torch::Tensor DiffusionUavLocImpl::satellite_latent(const torch::Tensor& satellite) {
  return vae->encode(satellite).mean * vae->config().scaling_factor;
}

torch::Tensor DiffusionUavLocImpl::decode_latent(const torch::Tensor& scaled) {
  return vae->decode(scaled / vae->config().scaling_factor).clamp(-1, 1);
}

ParamGroups DiffusionUavLocImpl::param_groups() const {
  ParamGroups groups;
  auto scale = [&](const std::string& n) {
    auto it = cfg_.lr_scale.find(n);
    return it == cfg_.lr_scale.end() ? 1.0 : it->second;
  };
  for (const auto& child : named_children()) {
    if (child.key() == "controlnet") continue;  // its trainable part is the LoRA group below
    std::vector<torch::Tensor> ps;
    for (auto& p : child.value()->parameters())
      if (p.requires_grad()) ps.push_back(p);
    if (!ps.empty()) groups.push_back({child.key(), ps, scale(child.key()), true});
  }
  // The ControlNet's trainable tensors: its LoRA adapters, and whatever of its own trains (the
  // condition embedding by default, everything when controlnet.trainable is set).
  std::vector<torch::Tensor> adapters, own;
  std::set<const void*> is_adapter;
  if (lora)
    for (const auto& p : lora->adapter_parameters()) is_adapter.insert(p.unsafeGetTensorImpl());
  for (auto& p : controlnet->parameters())
    if (p.requires_grad()) (is_adapter.count(p.unsafeGetTensorImpl()) ? adapters : own).push_back(p);
  if (!adapters.empty()) groups.push_back({"lora", adapters, scale("lora"), false});
  if (!own.empty()) groups.push_back({"controlnet", own, scale("controlnet"), true});
  return groups;
}

std::vector<std::tuple<std::string, int64_t, int64_t>> DiffusionUavLocImpl::parameter_report() const {
  std::vector<std::tuple<std::string, int64_t, int64_t>> rows;
  for (const auto& child : named_children()) {
    int64_t total = 0, train = 0;
    for (const auto& p : child.value()->parameters()) {
      total += p.numel();
      if (p.requires_grad()) train += p.numel();
    }
    rows.emplace_back(child.key(), total, train);
  }
  return rows;
}

std::vector<std::string> DiffusionUavLocImpl::trainable_names() const {
  std::vector<std::string> out;
  for (const auto& p : named_parameters())
    if (p.value().requires_grad()) out.push_back(p.key());
  return out;
}

}  // namespace dul
