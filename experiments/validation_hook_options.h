// The options and schemas of experiments/validation_hook.cc's plugins: torch-free, so dul-lite
// knows them.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "core/config/fields.h"
#include "core/registry/plugin_catalog.h"
#include "retrieval/eval_options.h"

namespace dul {

struct ValidationOptions {
  int64_t every_epochs = 1;
  DatasetEvalOptions eval;
  ComponentConfig dataset{"dataset", "none", true};  // none: the training dataset's evaluation sets
  ValidationOptions() { eval.max_queries = 200; }
  template <class V>
  void visit(V& v) {
    v("every_epochs", every_epochs, "validate every N epochs");
    v("eval", eval, "descriptor and scoring settings");
    v("dataset", dataset, "another dataset to validate on (none: the training dataset's evaluation sets)");
  }
  void validate() const { require(every_epochs >= 1, "every_epochs", "must be >= 1"); }
};

inline const PluginSchema<ValidationOptions> kValidationSchema(
    "hook", "validation", "retrieval metrics on the evaluation sets every N epochs (both directions)");

}  // namespace dul
