// The options and schemas of losses/uncertainty.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "losses/loss_options.h"

namespace dul {

struct UncertaintyOptions : LossCommon {
  double init_s = 0.0;
  std::vector<std::string> terms;  // empty: every term
  template <class V>
  void visit(V& v) {
    LossCommon::visit(v);
    v("init_s", init_s, "initial s_i = log sigma_i^2 of every term (0: effective weight 1)");
    v("terms", terms,
      "the terms weighed by learned uncertainty ([]: every enabled term); the others are added as weight x value");
  }
  void validate() const {
    LossCommon::validate();
    for (const auto& t : terms)
      require(!t.empty() && t.find('.') == std::string::npos, "terms", "'{}' cannot name a term", t);
  }
};

inline const PluginSchema<UncertaintyOptions> kUncertaintySchema(
    "loss", "uncertainty", "combiner: sum_i exp(-s_i) L_i + s_i with learned log-variances s_i, one per term");

}  // namespace dul
