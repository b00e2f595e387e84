#include "core/optim/optimizer_state.h"

#include <map>
#include <type_traits>

#include <c10/util/Type.h>
#include <fmt/format.h>

#include "core/error.h"
#include "core/registry/plugin_catalog.h"
#include "core/runtime/torch_compat.h"

namespace dul {

ParamStateReader::ParamStateReader(const std::map<std::string, torch::Tensor>& all, std::string prefix,
                                   const torch::Tensor& param, std::string source)
    : all_(all), prefix_(std::move(prefix)), source_(std::move(source)), param_(param) {}

bool ParamStateReader::has(const std::string& name) const { return all_.count(prefix_ + name) > 0; }

torch::Tensor ParamStateReader::get(const std::string& name) const {
  auto it = all_.find(prefix_ + name);
  if (it == all_.end()) return {};
  taken_.insert(it->first);
  if (!it->second.is_floating_point())
    throw FormatError(source_ + ": optimizer state '" + it->first + "' is not a floating-point tensor");
  if (it->second.sizes() != param_.sizes())
    throw FormatError(source_ + ": optimizer state '" + it->first + "' has shape " + shape_string(it->second.sizes()) +
                      " but its parameter has " + shape_string(param_.sizes()) + " (another model?)");
  return it->second.to(param_.device(), param_.scalar_type());
}

torch::Tensor ParamStateReader::need(const std::string& name) const {
  torch::Tensor v = get(name);
  if (!v.defined())
    throw FormatError(source_ + ": optimizer state '" + prefix_ + name +
                      "' is missing (the parameter has a step count)");
  return v;
}

int64_t ParamStateReader::step() const {
  auto it = all_.find(prefix_ + "step");
  if (it == all_.end()) throw FormatError(source_ + ": optimizer state '" + prefix_ + "step' is missing");
  taken_.insert(it->first);
  if (it->second.numel() != 1 || it->second.is_floating_point() || it->second.item<int64_t>() < 0)
    throw FormatError(source_ + ": optimizer state '" + it->first + "' is not one non-negative integer");
  return it->second.item<int64_t>();
}

OptimizerStateCodecs& OptimizerStateCodecs::instance() {
  static OptimizerStateCodecs codecs;
  return codecs;
}

void OptimizerStateCodecs::add(std::type_index type, Entry e, const char* source) {
  if (!e.codec.save || !e.codec.load) {
    registration_errors().push_back("optimizer state codec '" + e.optimizer + "' (" + source + ") lacks save or load");
    return;
  }
  if (entries_.count(type)) {
    registration_errors().push_back("duplicate optimizer state codec for '" + e.optimizer + "' (" + source + ")");
    return;
  }
  entries_.emplace(type, std::move(e));
}

const OptimizerStateCodecs::Entry* OptimizerStateCodecs::find(const torch::optim::Optimizer& opt) const {
  auto it = entries_.find(std::type_index(typeid(opt)));
  return it == entries_.end() ? nullptr : &it->second;
}

std::string optimizer_name(const torch::optim::Optimizer& opt) {
  const auto* e = OptimizerStateCodecs::instance().find(opt);
  return e ? e->optimizer : c10::demangle(typeid(opt).name());
}

bool optimizer_keeps_state_per_step(const torch::optim::Optimizer& opt) {
  const auto* e = OptimizerStateCodecs::instance().find(opt);
  return e && e->codec.state_after_first_step;
}

namespace {

const OptimizerStateCodec& codec_of(const torch::optim::Optimizer& opt, const std::string& what) {
  const auto* e = OptimizerStateCodecs::instance().find(opt);
  if (!e)
    throw Error(
        what + ": the optimizer " + c10::demangle(typeid(opt).name()) +
        " registers no state codec (an OptimizerStateRegistration beside its factory: core/optim/optimizer_state.h)");
  return e->codec;
}

}  // namespace

NamedTensors optimizer_state(torch::optim::Optimizer& opt) {
  const OptimizerStateCodec& codec = codec_of(opt, "checkpoint: cannot save the optimizer state");
  NamedTensors out;
  auto& state = opt.state();
  using Map = std::decay_t<decltype(state)>;
  auto& groups = opt.param_groups();
  for (size_t g = 0; g < groups.size(); ++g) {
    for (size_t i = 0; i < groups[g].params().size(); ++i) {
      auto it = state.find(compat::optimizer_state_key<Map>(groups[g].params()[i]));
      if (it == state.end()) continue;
      const std::string pre = fmt::format("group{}.param{}.", g, i);
      codec.save(*it->second,
                 [&](const std::string& name, const torch::Tensor& t) { out.emplace_back(pre + name, t); });
    }
  }
  return out;
}

int64_t load_optimizer_state(torch::optim::Optimizer& opt, const NamedTensors& named, const std::string& source) {
  const OptimizerStateCodec& codec = codec_of(opt, source + ": cannot restore the optimizer state");
  std::map<std::string, torch::Tensor> all;
  for (const auto& [n, v] : named) all[n] = v;
  std::set<std::string> taken;
  auto& state = opt.state();
  using Map = std::decay_t<decltype(state)>;
  auto& groups = opt.param_groups();
  int64_t restored = 0;
  for (size_t g = 0; g < groups.size(); ++g) {
    for (size_t i = 0; i < groups[g].params().size(); ++i) {
      const auto& p = groups[g].params()[i];
      ParamStateReader in(all, fmt::format("group{}.param{}.", g, i), p, source);
      std::unique_ptr<torch::optim::OptimizerParamState> s = codec.load(in);
      taken.insert(in.taken().begin(), in.taken().end());
      if (!s) continue;
      state[compat::optimizer_state_key<Map>(p)] = std::move(s);
      ++restored;
    }
  }
  // What no parameter took was saved by another optimizer or for another set of parameters: a
  // resume that dropped it would restart that state in silence.
  for (const auto& [n, v] : all)
    if (!taken.count(n))
      throw FormatError(source + ": '" + n + "' is no state the optimizer '" + optimizer_name(opt) +
                        "' takes for its parameters (saved by another optimizer, or for other parameters?)");
  return restored;
}

}  // namespace dul
