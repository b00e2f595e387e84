// dul weights inspect | diff      (apps/cmd_weights_files.cc)
// dul weights keys --module M --preset P         the names and shapes a component expects
// dul weights check --module M --preset P FILE   a checkpoint's fit to a component
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include "apps/cmd_weights_files.h"
#include "modules/component_keys.h"
#include "modules/weights.h"

namespace dul::apps {
namespace {

int keys(const std::string& module, const std::string& preset_name) {
  Preset preset;
  Field<Preset>::read(ConfigNode::scalar(preset_name, false, SourceLoc{"--preset", 0, 0}), preset, "--preset");
  auto m = build_component_alone(module, preset);
  for (const auto& [name, t] : component_tensors(module, *m)) fmt::print("{}\t{}\n", name, shape_string(t.sizes()));
  return 0;
}

int check(const std::string& module, const std::string& preset_name, const std::string& file) {
  Preset preset;
  Field<Preset>::read(ConfigNode::scalar(preset_name, false, SourceLoc{"--preset", 0, 0}), preset, "--preset");
  auto m = build_component_alone(module, preset);
  const LoadReport r = check_weights(*m, file);
  for (const auto& k : r.missing) fmt::print("missing:    {}\n", k);
  for (const auto& k : r.mismatched) fmt::print("mis-shaped: {}\n", k);
  for (const auto& k : r.unexpected) fmt::print("unexpected: {}\n", k);
  fmt::print("{} against {} ({}): {} match, {} missing, {} mis-shaped, {} unexpected{}\n", file, module, preset_name,
             r.loaded, r.missing.size(), r.mismatched.size(), r.unexpected.size(),
             r.prefix_used.empty() ? "" : " (keys under '" + r.prefix_used + "')");
  return r.ok() ? 0 : 1;
}

}  // namespace

Runner setup_weights(CLI::App& sub) {
  Runner files = setup_weights_files(sub);
  auto file = std::make_shared<std::string>();
  auto module = std::make_shared<std::string>();
  auto preset = std::make_shared<std::string>("sd15");
  CLI::App* ks =
      sub.add_subcommand("keys", "the parameter names and shapes a component expects (name<TAB>[d0, d1, ...])");
  ks->add_option("--module", *module, "a module plugin: vae, controlnet, lora, prompt_encoder, ...")->required();
  ks->add_option("--preset", *preset, "tiny or sd15")->capture_default_str();
  CLI::App* ck = sub.add_subcommand("check", "missing, unexpected and mis-shaped keys of a checkpoint for a component");
  ck->add_option("--module", *module, "a module plugin")->required();
  ck->add_option("--preset", *preset, "tiny or sd15")->capture_default_str();
  ck->add_option("file", *file, "safetensors checkpoint")->required();
  return [=] {
    if (ks->parsed()) return keys(*module, *preset);
    if (ck->parsed()) return check(*module, *preset, *file);
    return files();
  };
}

const CommandSetup kWeightsSetup("weights", setup_weights, Reach::TorchOnly);

}  // namespace dul::apps
