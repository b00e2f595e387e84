// The options and schemas of losses/swt.cc's plugins: torch-free, so dul-lite knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "losses/loss_options.h"

namespace dul {

enum class Wavelet { Haar, Db2 };
inline const EnumTable<Wavelet>& enum_table(Wavelet) {
  static const EnumTable<Wavelet> t = {{"haar", Wavelet::Haar}, {"db2", Wavelet::Db2}};
  return t;
}

struct SwtLossOptions : LossCommon {
  Wavelet wavelet = Wavelet::Haar;
  int levels = 3;
  std::vector<double> level_weights;  // empty: 1 for every level
  bool learnable = false;
  bool mean_one = true;
  template <class V>
  void visit(V& v) {
    LossCommon::visit(v);
    v("wavelet", wavelet, "the wavelet: haar or db2 (orthonormal filters, periodic boundaries)");
    v("levels", levels, "number of decomposition levels L (level j uses filters dilated by 2^(j-1))");
    v("level_weights", level_weights,
      "per-level weights, finest first ([]: 1 for every level); the initial values when learnable");
    v("learnable", learnable,
      "learn the level weights: w_j = softplus(r_j), r_j initialised so that w_j = level_weights[j]");
    v("mean_one", mean_one,
      "learnable only: rescale the learned weights to mean 1, so training can move emphasis between levels but cannot "
      "shrink the term to zero");
  }
  void validate() const {
    LossCommon::validate();
    require(levels >= 1 && levels <= 10, "levels", "must lie in [1, 10], got {}", levels);
    require(level_weights.empty() || static_cast<int>(level_weights.size()) == levels, "level_weights",
            "needs one weight per level ({}), got {}", levels, level_weights.size());
    for (double x : level_weights) {
      require(x >= 0, "level_weights", "weights must be >= 0, got {}", x);
      require(!learnable || x > 0, "level_weights", "learnable weights must start > 0, got {}", x);
    }
  }
};

inline const PluginSchema<SwtLossOptions> kSwtSchema(
    "loss", "swt", "L1 between stationary wavelet (haar, db2) detail bands per level, preset or learned level weights");

}  // namespace dul
