// Helpers shared by the loss suites.
#pragma once

#include <memory>
#include <string>

#include "core/config/component.h"
#include "core/config/yaml_io.h"
#include "core/registry/build_context.h"
#include "core/registry/registry.h"
#include "losses/loss.h"

namespace dul {

// A loss term built through the registry from a YAML component (`type: swt\nlevels: 2\n`).
inline std::shared_ptr<Loss> make_loss(const std::string& yaml) {
  ComponentConfig spec("loss", "none");
  Field<ComponentConfig>::read(parse_yaml(yaml, "test.yaml"), spec, "losses.x");
  BuildContext ctx;
  return build_component<LossFamily>(spec, ctx);
}

inline bool has_log(const LogValues& log, const std::string& key) {
  for (const auto& kv : log)
    if (kv.first == key) return true;
  return false;
}

inline double log_value(const LogValues& log, const std::string& key) {
  for (const auto& kv : log)
    if (kv.first == key) return kv.second;
  return std::nan("");
}

}  // namespace dul
