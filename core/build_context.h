// What a plugin factory receives besides its own options: the device and dtype, and values
// that come from data or from other components (channel counts, parameter groups, ...), so
// that YAML never repeats them.
#pragma once

#include <any>
#include <cstdint>
#include <map>
#include <string>

#include "core/error.h"

namespace dul {

struct BuildContext {
  // Torch-free, so dul-lite builds datasets: factories read it as torch::Device(ctx.device).
  std::string device = "cpu";  // cpu, cuda or cuda:N
  std::map<std::string, int64_t> ints;      // e.g. "in_channels", "total_steps"
  std::map<std::string, std::any> objects;  // e.g. "param_groups", "optimizer"

  bool has_int(const std::string& key) const { return ints.count(key) != 0; }
  int64_t get_int(const std::string& key) const {
    auto it = ints.find(key);
    if (it == ints.end()) throw Error("build context lacks the integer '" + key + "'");
    return it->second;
  }
  int64_t get_int(const std::string& key, int64_t fallback) const {
    auto it = ints.find(key);
    return it == ints.end() ? fallback : it->second;
  }
  template <class T>
  T& get(const std::string& key) {
    auto it = objects.find(key);
    if (it == objects.end()) throw Error("build context lacks the object '" + key + "'");
    T* p = std::any_cast<T>(&it->second);
    if (!p) throw Error("build context object '" + key + "' has another type");
    return *p;
  }
};

}  // namespace dul
