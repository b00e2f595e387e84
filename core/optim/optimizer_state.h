// Optimizer state in checkpoints: each optimizer plugin registers the codec of its own
// per-parameter state next to its factory, keyed by the torch optimizer type it builds:
//
//   const OptimizerStateRegistration<torch::optim::Adam> kAdamState("adam", codec);
//
// The checkpoint names a parameter's tensors "group<g>.param<i>.<name>" (group and index in the
// optimizer's param groups). Saving an optimizer whose type registered no codec is an error, as
// is a state on resume that the run's optimizer cannot take (another optimizer's tensors, more
// parameters than it has): both name the file and the optimizer.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <set>
#include <string>
#include <typeindex>
#include <typeinfo>

#include <torch/optim/optimizer.h>

#include "core/io/tensor_io.h"

namespace dul {

// One parameter's saved tensors, read by a codec's load. Each tensor comes on the parameter's
// device and dtype, of the parameter's shape (checked, with the key named); `step` is one
// non-negative integer. Reading marks a tensor as taken: one that nothing took is an error.
class ParamStateReader {
 public:
  ParamStateReader(const std::map<std::string, torch::Tensor>& all, std::string prefix, const torch::Tensor& param,
                   std::string source);
  bool has(const std::string& name) const;
  torch::Tensor get(const std::string& name) const;   // undefined when absent
  torch::Tensor need(const std::string& name) const;  // an error naming the key when absent
  int64_t step() const;                               // the integer tensor "step" (needed)
  const std::set<std::string>& taken() const { return taken_; }

 private:
  const std::map<std::string, torch::Tensor>& all_;
  std::string prefix_, source_;
  const torch::Tensor& param_;
  mutable std::set<std::string> taken_;
};

struct OptimizerStateCodec {
  // A parameter's state as named tensors (put(name, tensor)); what is not set is not saved.
  std::function<void(const torch::optim::OptimizerParamState& state,
                     const std::function<void(const std::string&, const torch::Tensor&)>& put)>
      save;
  // Back from a checkpoint; null when the file holds nothing for this parameter (never stepped).
  std::function<std::unique_ptr<torch::optim::OptimizerParamState>(const ParamStateReader& in)> load;
  // Whether every parameter has a state once the optimizer has stepped (Adam's moments; SGD keeps
  // none without momentum): a checkpoint past step 0 with none at all had its file replaced.
  bool state_after_first_step = false;
};

struct OptimizerStateCodecs {
  struct Entry {
    std::string optimizer;  // the plugin's name
    OptimizerStateCodec codec;
  };
  static OptimizerStateCodecs& instance();
  void add(std::type_index type, Entry e, const char* source);
  // The codec of an optimizer's dynamic type, or null.
  const Entry* find(const torch::optim::Optimizer& opt) const;

 private:
  std::map<std::type_index, Entry> entries_;
};

template <class TorchOptimizer>
struct OptimizerStateRegistration {
  OptimizerStateRegistration(const char* optimizer, OptimizerStateCodec codec, const char* source = __builtin_FILE()) {
    OptimizerStateCodecs::instance().add(std::type_index(typeid(TorchOptimizer)), {optimizer, std::move(codec)},
                                         source);
  }
};

// Every parameter's state as named tensors, through the optimizer's codec.
NamedTensors optimizer_state(torch::optim::Optimizer& opt);
// The state's tensors become the optimizer's own (not copied): from a checkpoint file that is
// free; from a live optimizer, pass copies. Returns how many parameters' states it restored.
// `source` (the file) is named in every error.
int64_t load_optimizer_state(torch::optim::Optimizer& opt, const NamedTensors& named, const std::string& source);
// Whether the optimizer's state exists for every parameter after its first step (the codec's
// state_after_first_step; false for an optimizer without a codec).
bool optimizer_keeps_state_per_step(const torch::optim::Optimizer& opt);
// The optimizer's plugin name where its type registered a codec, else its C++ type.
std::string optimizer_name(const torch::optim::Optimizer& opt);

}  // namespace dul
