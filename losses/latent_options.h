// The options and schemas of losses/latent.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "losses/loss_options.h"

namespace dul {

enum class LatentKind { L1, Mse, Cosine, InfoNce };
inline const EnumTable<LatentKind>& enum_table(LatentKind) {
  static const EnumTable<LatentKind> t = {{"l1", LatentKind::L1},
                                          {"mse", LatentKind::Mse},
                                          {"cosine", LatentKind::Cosine},
                                          {"infonce", LatentKind::InfoNce}};
  return t;
}

struct LatentLossOptions : LossCommon {
  // infonce is dul's default (measured best on the synthetic ablations, docs/losses.md); the
  // paper's configs set mse, the plainest reading of a term the paper gives no formula for.
  LatentKind kind = LatentKind::InfoNce;
  double temperature = 0.07;
  bool learn_temperature = false;
  double min_temperature = 0.01;
  double max_temperature = 1.0;
  bool symmetric = true;
  bool mask_same_label = true;
  template <class V>
  void visit(V& v) {
    LossCommon::visit(v);
    v("kind", kind, "l1, mse, cosine or infonce (in-batch negatives; the default, measured best: docs/losses.md)");
    v("temperature", temperature, "infonce: the (initial) temperature T");
    v("learn_temperature", learn_temperature, "infonce: learn T as logit_scale = log(1 / T)");
    v("min_temperature", min_temperature, "infonce: lower clamp of a learned T");
    v("max_temperature", max_temperature, "infonce: upper clamp of a learned T");
    v("symmetric", symmetric, "infonce: average the pred->target and target->pred directions");
    v("mask_same_label", mask_same_label,
      "infonce: do not use other samples of the same place (equal labels) as negatives");
  }
  void validate() const {
    LossCommon::validate();
    require(min_temperature > 0 && min_temperature <= max_temperature, "min_temperature",
            "needs 0 < min_temperature <= max_temperature, got {} and {}", min_temperature, max_temperature);
    require(temperature >= min_temperature && temperature <= max_temperature, "temperature",
            "must lie in [min_temperature, max_temperature] = [{}, {}], got {}", min_temperature, max_temperature,
            temperature);
  }
};

inline const PluginSchema<LatentLossOptions> kLatentSchema(
    "loss", "latent",
    "alignment of the predicted and the satellite latent: l1, mse, cosine or symmetric in-batch InfoNCE");

}  // namespace dul
