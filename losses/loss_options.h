// torch-free options
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"

namespace dul {

// Keys every term has; terms' options structs derive from it.
struct LossCommon {
  double weight = 1.0;
  template <class V>
  void visit(V& v) {
    v("weight", weight, "multiplier of this term when no combiner (uncertainty) is configured");
  }
  // A negative weight would maximise its term. Options with a validate() of their own call it.
  void validate() const { require(weight >= 0, "weight", "must be >= 0, got {}", weight); }
};

}  // namespace dul
