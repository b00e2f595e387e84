// Lite too: dul-lite compiles this file, without LibTorch (cmake/front_end.cmake).
#include "experiments/experiment_config.h"

#include "core/config/loader.h"

namespace dul {

void RunOptions::validate() const {
  require(!name.empty(), "name", "must not be empty");
  require(threads >= 0, "threads", "must be >= 0, got {}", threads);
  require(device == "auto" || device == "cpu" || device.rfind("cuda", 0) == 0, "device",
          "must be auto, cpu, cuda or cuda:N, got '{}'", device);
  require(dtype == "float32" || dtype == "float64", "dtype", "must be float32 or float64, got '{}'", dtype);
  static const char* levels[] = {"trace", "debug", "info", "warn", "error", "off"};
  require(std::find(std::begin(levels), std::end(levels), log_level) != std::end(levels), "log_level",
          "must be one of trace, debug, info, warn, error, off; got '{}'", log_level);
}

ComponentMap default_losses() {
  ComponentMap m("loss");
  for (const char* t : {"perceptual", "swt", "mask", "latent", "uncertainty"})
    m.items.emplace_back(t, ComponentConfig("loss", t, true));
  return m;
}

ComponentList default_hooks() {
  ComponentList l("hook");
  for (const char* t : {"lr_schedule", "checkpoint", "logger", "tensorboard", "timing"})
    l.items.emplace_back("hook", t);
  return l;
}

ConfigNode ResolvedConfig::resolved() const { return write_options(config); }

namespace {
// losses.uncertainty.terms must name enabled terms. The loss build checks it too, but only when a
// run starts; here `dul config` and every command that resolves a config name the file and line
// (an ablation that switches a term off must also drop it from the terms).
void check_uncertainty_terms(const ComponentMap& losses) {
  const ComponentConfig* unc = nullptr;
  for (const auto& [name, c] : losses.items)
    if (c.enabled() && c.type == "uncertainty") unc = &c;
  if (!unc) return;
  const ConfigNode* terms = unc->options.find("terms");
  if (!terms || !terms->is_sequence()) return;
  for (const auto& t : terms->items()) {
    bool on = false;
    for (const auto& [name, c] : losses.items) on = on || (name == t.text() && c.enabled());
    if (!on)
      throw ConfigError(t.loc().str() + ": " + unc->path + ".terms: '" + t.text() +
                        "' is not an enabled loss term (switched off with `none`, or not in losses)");
  }
}
}  // namespace

ResolvedConfig resolve_experiment(const std::string& path, const std::vector<std::string>& overrides) {
  ResolvedConfig out;
  out.tree = load_config(path);
  apply_overrides(out.tree, overrides);
  read_options(out.tree, out.config, "");
  check_uncertainty_terms(out.config.losses);
  return out;
}

}  // namespace dul
