#include "core/train/hook.h"

namespace dul {

nlohmann::json TrainState::to_json() const {
  return {{"step", step},
          {"epoch", epoch},
          {"batch_in_epoch", batch_in_epoch},
          {"samples", samples},
          {"skipped_steps", skipped_steps},
          {"metrics", metrics}};
}

TrainState TrainState::from_json(const nlohmann::json& j) {
  TrainState s;
  s.step = j.value("step", int64_t(0));
  s.epoch = j.value("epoch", int64_t(0));
  s.batch_in_epoch = j.value("batch_in_epoch", int64_t(0));
  s.samples = j.value("samples", int64_t(0));
  s.skipped_steps = j.value("skipped_steps", int64_t(0));
  if (j.contains("metrics")) s.metrics = j["metrics"].get<std::map<std::string, double>>();
  return s;
}

}  // namespace dul
