#include "modules/weights.h"

#include <algorithm>
#include <map>
#include <set>

#include <torch/torch.h>

#include "core/error.h"
#include "core/runtime/log.h"

namespace dul {

namespace {

void collect(const torch::nn::Module& m, const std::string& prefix, bool buffers, NamedTensors& out) {
  for (const auto& p : m.named_parameters(/*recurse=*/false)) out.emplace_back(prefix + p.key(), p.value());
  if (buffers)
    for (const auto& b : m.named_buffers(/*recurse=*/false)) out.emplace_back(prefix + b.key(), b.value());
  for (const auto& c : m.named_children()) collect(*c.value(), prefix + c.key() + ".", buffers, out);
}

std::string rename(std::string key, const LoadOptions& o) {
  for (const auto& [from, to] : o.renames) {
    size_t pos;
    while ((pos = key.find(from)) != std::string::npos) key.replace(pos, from.size(), to);
  }
  return key;
}

bool is_lora(const std::string& name) {
  return name.find(".lora_A.") != std::string::npos || name.find(".lora_B.") != std::string::npos;
}

struct Plan {
  LoadReport report;
  std::vector<std::pair<torch::Tensor, const TensorInfo*>> copies;  // target, source
};

Plan plan(const torch::nn::Module& m, const SafetensorsFile& f, const LoadOptions& o) {
  Plan p;
  NamedTensors targets = state_dict(m);
  std::map<std::string, torch::Tensor> by_name;
  for (auto& [n, t] : targets) by_name[n] = t;
  // The file's keys, renamed, under the prefix (auto: the one that matches most target names).
  auto keys_with = [&](const std::string& prefix) {
    std::map<std::string, const TensorInfo*> keys;
    for (const auto& info : f.tensors()) {
      if (!prefix.empty() && info.name.rfind(prefix, 0) != 0) continue;
      keys[rename(info.name.substr(prefix.size()), o)] = &info;
    }
    return keys;
  };
  std::string prefix = o.prefix;
  if (prefix.empty()) {
    std::map<std::string, int> candidates{{"", 0}};
    for (const auto& info : f.tensors()) {
      for (size_t dot = info.name.find('.'); dot != std::string::npos; dot = info.name.find('.', dot + 1))
        candidates.emplace(info.name.substr(0, dot + 1), 0);
      if (candidates.size() > 64) break;
    }
    int best = -1;
    for (auto& [pre, score] : candidates) {
      for (const auto& [k, info] : keys_with(pre)) score += by_name.count(k) ? 1 : 0;
      if (score > best) best = score, prefix = pre;
    }
  }
  p.report.prefix_used = prefix;
  const auto keys = keys_with(prefix);
  for (const auto& [name, target] : by_name) {
    auto it = keys.find(name);
    if (it == keys.end()) {
      if (!(o.skip_missing_lora && is_lora(name))) p.report.missing.push_back(name);
      continue;
    }
    const TensorInfo& info = *it->second;
    std::vector<int64_t> shape = info.shape;
    // A linear layer's weight stored as a 1x1 conv (LDM) loads squeezed.
    if (target.dim() == 2 && shape.size() > 2 &&
        std::all_of(shape.begin() + 2, shape.end(), [](int64_t d) { return d == 1; }))
      shape.resize(2);
    if (shape != target.sizes().vec()) {
      p.report.mismatched.push_back(name + " (file " + shape_string(info.shape) + ", model " +
                                    shape_string(target.sizes()) + ")");
      continue;
    }
    p.copies.emplace_back(target, &info);
  }
  for (const auto& [k, info] : keys)
    if (!by_name.count(k)) p.report.unexpected.push_back(info->name);
  p.report.loaded = static_cast<int64_t>(p.copies.size());
  return p;
}

}  // namespace

NamedTensors state_dict(const torch::nn::Module& m, bool with_buffers) {
  NamedTensors out;
  collect(m, "", with_buffers, out);
  return out;
}

std::string LoadReport::summary(size_t max_items) const {
  std::string s = std::to_string(loaded) + " loaded";
  auto list = [&](const char* what, const std::vector<std::string>& v) {
    if (v.empty()) return;
    s += ", " + std::to_string(v.size()) + " " + what + ":";
    for (size_t i = 0; i < v.size() && i < max_items; ++i) s += " " + v[i];
    if (v.size() > max_items) s += " ...";
  };
  list("missing", missing);
  list("mis-shaped", mismatched);
  list("unexpected", unexpected);
  return s;
}

LoadReport check_weights(const torch::nn::Module& m, const std::string& path, const LoadOptions& o) {
  const SafetensorsFile f = SafetensorsFile::open(path);
  return plan(m, f, o).report;
}

LoadReport load_weights(torch::nn::Module& m, const std::string& path, const LoadOptions& o) {
  const SafetensorsFile f = SafetensorsFile::open(path);
  Plan p = plan(m, f, o);
  if (o.strict && !p.report.ok()) throw FormatError(path + ": does not fit the model: " + p.report.summary());
  torch::NoGradGuard ng;
  for (auto& [target, info] : p.copies) {
    torch::Tensor src = read_tensor(f, *info).view(target.sizes());
    target.copy_(src.to(target.dtype()));
  }
  if (!p.report.unexpected.empty())
    spdlog::info("{}: {} tensors not used by the model (e.g. {})", path, p.report.unexpected.size(),
                 p.report.unexpected.front());
  return p.report;
}

void save_weights(const torch::nn::Module& m, const std::string& path, bool with_buffers,
                  const std::map<std::string, std::string>& metadata) {
  save_safetensors(path, state_dict(m, with_buffers), metadata);
}

}  // namespace dul
