// Every module plugin the sources register, whatever its role (modules/roles.h): it builds
// alone at the tiny preset, fills a role, gives that role's shapes, its trainable parameters
// (the method's defaults) get a gradient, and its tensors survive a safetensors round trip into
// a freshly initialised copy. A new module plugin is checked here without editing this file.
#include <gtest/gtest.h>

#include <ATen/CPUGeneratorImpl.h>
#include <torch/torch.h>

#include <map>
#include <set>
#include <string>

#include "core/config/yaml_io.h"
#include "core/error.h"
#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "modules/component_keys.h"
#include "modules/model.h"
#include "modules/weights.h"
#include "tests/test_util.h"

namespace dul {
namespace {

// The ControlNet's inputs and outputs at the tiny preset, to feed the heads and the decoder.
struct Features {
  torch::Tensor z, t, tokens, cond;
  ControlNetOutput out;
};

Features controlnet_features() {
  auto cn = std::dynamic_pointer_cast<ControlNetRole>(build_component_alone("controlnet", Preset::Tiny));
  const ControlNetConfig& c = cn->config();
  Features f;
  f.z = torch::randn({2, c.in_channels, 8, 8});
  f.t = torch::tensor({10, 500}, torch::kLong);
  f.tokens = torch::randn({2, 5, c.cross_attention_dim});
  f.cond = torch::rand({2, c.conditioning_channels, 64, 64});
  torch::NoGradGuard ng;
  f.out = cn->forward(f.z, f.t, f.tokens, f.cond);
  return f;
}

// Runs `m` as its role with inputs of the right shapes, checks the output shapes, and returns a
// scalar of its outputs (undefined: the role has no forward to differentiate). Names its role.
torch::Tensor exercise(torch::nn::Module& m, const Features& f, std::string& role) {
  const torch::Tensor image = torch::rand({2, 3, 64, 64}) * 2 - 1;
  if (auto* v = dynamic_cast<VaeRole*>(&m)) {
    role = "vae";
    const Posterior p = v->encode(image);
    const int64_t s = 64 / v->config().downscale();
    EXPECT_EQ(p.mean.sizes(), (std::vector<int64_t>{2, v->config().latent_channels, s, s}));
    EXPECT_EQ(p.logvar.sizes(), p.mean.sizes());
    const torch::Tensor back = v->decode(p.mean);
    EXPECT_EQ(back.sizes(), image.sizes());
    return back.pow(2).mean() + p.mean.pow(2).mean();
  }
  if (auto* c = dynamic_cast<ControlNetRole*>(&m)) {
    role = "controlnet";
    const ControlNetOutput o = c->forward(f.z, f.t, f.tokens, f.cond);
    EXPECT_EQ(o.mid_feature.size(0), 2);
    EXPECT_EQ(o.mid_residual.sizes(), o.mid_feature.sizes());
    EXPECT_EQ(o.down_features.size(), o.down_residuals.size());
    torch::Tensor s = o.mid_feature.pow(2).mean();
    for (const auto& d : o.down_residuals) s = s + d.pow(2).mean();
    return s;
  }
  if (auto* e = dynamic_cast<PromptEncoderRole*>(&m)) {
    role = "prompt_encoder";
    const PromptFeatures p = e->forward(image);
    EXPECT_EQ(p.global.sizes(), (std::vector<int64_t>{2, e->feature_dim()}));
    EXPECT_EQ(p.spatial.size(1), e->feature_dim());
    return p.global.pow(2).mean();
  }
  if (auto* p = dynamic_cast<ProjectorRole*>(&m)) {
    role = "projector";
    auto enc = std::dynamic_pointer_cast<PromptEncoderRole>(build_component_alone("prompt_encoder", Preset::Tiny));
    PromptFeatures in;
    {
      torch::NoGradGuard ng;
      in = enc->forward(image);
    }
    const torch::Tensor tokens = p->forward(in);
    EXPECT_EQ(tokens.size(0), 2);
    EXPECT_EQ(tokens.size(2), p->dim());
    if (p->tokens() > 0) EXPECT_EQ(tokens.size(1), p->tokens());
    return tokens.pow(2).mean();
  }
  if (auto* tp = dynamic_cast<TextPromptRole*>(&m)) {
    role = "text_prompt";
    const torch::Tensor in = torch::randn({2, tp->tokens(), tp->dim()});
    const torch::Tensor out = tp->forward(in);
    EXPECT_EQ(out.sizes(), in.sizes());
    return out.pow(2).mean();
  }
  if (auto* g = dynamic_cast<CondEncoderRole*>(&m)) {
    role = "cond_encoder";
    const torch::Tensor priors = torch::rand({2, 3, 64, 64});
    const torch::Tensor out = g->forward(priors, torch::ones({2, 3}));
    EXPECT_EQ(out.sizes(), priors.sizes());
    return out.pow(2).mean();
  }
  if (auto* h = dynamic_cast<LatentHeadRole*>(&m)) {
    role = "latent_head";
    const torch::Tensor z = h->forward(f.out.mid_feature);
    EXPECT_EQ(z.sizes(), f.z.sizes());  // a latent of the noised latent's shape
    return z.pow(2).mean();
  }
  if (auto* d = dynamic_cast<PixelDecoderRole*>(&m)) {
    role = "pixel_decoder";
    const torch::Tensor img = d->forward(f.out.mid_feature, f.out.down_features);
    EXPECT_EQ(img.sizes(), (std::vector<int64_t>{2, 3, 64, 64}));
    EXPECT_LE(img.abs().max().item<float>(), 1.0f);  // tanh
    return img.pow(2).mean();
  }
  if (auto* n = dynamic_cast<NoiseScheduleRole*>(&m)) {
    role = "noise";
    EXPECT_EQ(n->add_noise(f.z, torch::randn_like(f.z), f.t).sizes(), f.z.sizes());
    torch::Generator gen = at::detail::createCPUGenerator(3);
    const torch::Tensor t = n->sample_t(64, gen);
    EXPECT_GE(t.min().item<int64_t>(), n->options().t_min);
    EXPECT_LE(t.max().item<int64_t>(), n->options().t_max);
    return {};
  }
  if (auto* l = dynamic_cast<LoraRole*>(&m)) {
    role = "lora";
    EXPECT_FALSE(l->adapter_parameters().empty());
    return {};
  }
  return {};
}

TEST(ModuleConformance, EveryRegisteredModuleFillsItsRole) {
  const std::set<std::string> names = test::registrations_in_sources().at("module");
  ASSERT_GE(names.size(), 10u);
  torch::manual_seed(0);
  const Features f = controlnet_features();
  std::set<std::string> roles;
  for (const std::string& name : names) {
    SCOPED_TRACE(name);
    torch::manual_seed(1);
    const auto m = build_component_alone(name, Preset::Tiny);
    std::string role;
    const torch::Tensor loss = exercise(*m, f, role);
    if (role.empty()) {
      ADD_FAILURE() << name << " implements no role of modules/roles.h";
      continue;
    }
    roles.insert(role);
    if (loss.defined() && loss.requires_grad()) {  // frozen by default (vae, prompt_encoder): nothing trains
      loss.backward();
      for (const auto& p : m->named_parameters())
        if (p.value().requires_grad()) EXPECT_TRUE(p.value().grad().defined()) << "no gradient reaches " << p.key();
    }

    // Its tensors, saved and loaded into a copy initialised from another seed.
    test::TempDir d;
    const NamedTensors saved = component_tensors(name, *m);
    ASSERT_FALSE(saved.empty());
    save_safetensors(d.file("w.safetensors"), saved);
    torch::manual_seed(2);
    const auto copy = build_component_alone(name, Preset::Tiny);
    if (auto* lora = dynamic_cast<LoraRole*>(copy.get()))
      lora->load_adapter(d.file("w.safetensors"));
    else
      load_weights(*copy, d.file("w.safetensors"));
    std::map<std::string, torch::Tensor> back;
    for (const auto& [n, t] : component_tensors(name, *copy)) back[n] = t;
    for (const auto& [n, t] : saved) EXPECT_TRUE(back.count(n) && torch::equal(back.at(n), t)) << n;
  }
  EXPECT_EQ(roles.size(), 10u) << "every role of modules/roles.h has a plugin";
}

// A slot given a plugin of another role says so, with the file and the slot.
TEST(ModuleConformance, ASlotRefusesAPluginOfAnotherRole) {
  const ModelConfig cfg =
      parse_options<ModelConfig>(parse_yaml("preset: tiny\nlatent_head: {type: cond_encoder}\n", "m.yaml"), "model");
  BuildContext ctx;
  try {
    DiffusionUavLoc m(cfg, ctx);
    ADD_FAILURE() << "a cond_encoder was accepted as the latent_head";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("model.latent_head: type 'cond_encoder' is not a latent_head"),
              std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("m.yaml"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace dul
