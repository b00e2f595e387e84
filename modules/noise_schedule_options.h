// The options and schemas of modules/noise_schedule.cc's plugins: torch-free, so dul-lite knows
// them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

enum class BetaSchedule { ScaledLinear, Linear };
inline const EnumTable<BetaSchedule>& enum_table(BetaSchedule) {
  static const EnumTable<BetaSchedule> t = {{"scaled_linear", BetaSchedule::ScaledLinear},
                                            {"linear", BetaSchedule::Linear}};
  return t;
}

struct NoiseScheduleOptions {
  int64_t num_train_timesteps = 1000;
  double beta_start = 0.00085, beta_end = 0.012;
  BetaSchedule schedule = BetaSchedule::ScaledLinear;
  int64_t t_min = 0, t_max = 999;  // training draws t uniformly in [t_min, t_max] per sample
  int64_t t_star = 200;            // inference (descriptors); chosen on validation by dul select-t
  template <class V>
  void visit(V& v) {
    v("num_train_timesteps", num_train_timesteps, "T of the DDPM schedule");
    v("beta_start", beta_start, "first beta");
    v("beta_end", beta_end, "last beta");
    v("schedule", schedule, "scaled_linear (Stable Diffusion) or linear");
    v("t_min", t_min, "training: smallest noise step drawn");
    v("t_max", t_max, "training: largest noise step drawn");
    v("t_star", t_star, "inference: the fixed noise step of the query descriptors");
  }
  void validate() const;
};

inline void NoiseScheduleOptions::validate() const {
  require(num_train_timesteps >= 2, "num_train_timesteps", "must be >= 2");
  require(beta_start > 0 && beta_end > beta_start && beta_end < 1, "beta_end", "needs 0 < beta_start < beta_end < 1");
  require(t_min >= 0 && t_max >= t_min && t_max < num_train_timesteps, "t_max",
          "needs 0 <= t_min <= t_max < num_train_timesteps");
  require(t_star >= 0 && t_star < num_train_timesteps, "t_star", "must lie in [0, num_train_timesteps), got {}",
          t_star);
}

inline const PluginSchema<NoiseScheduleOptions> kNoiseSchema(
    "module", "noise_schedule",
    "DDPM schedule (scaled_linear 0.00085..0.012 over 1000 steps), add_noise, training and inference t");

}  // namespace dul
