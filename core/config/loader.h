// Config files with inheritance and command-line overrides.
//
//   _base_: ../base.yaml            # or a list; paths relative to this file; merged in order,
//                                   # then this file on top. Cycles are an error.
//   model:
//     lora: {_delete_: true, rank: 4}   # replace the inherited section instead of merging it
//
// Overrides are dotted paths with YAML-typed values: `optim.lr=1e-4`, `model.lora.rank=8`,
// `hooks.0.every=10` (a number indexes a list; one past its end appends), `data.views=[1, 2]`,
// `losses._delete_=true` (empties a section). Setting a key inside a component written as its
// bare type (`- logger`) turns it into `{type: logger, ...}`.
#pragma once

#include <string>
#include <vector>

#include "core/config/node.h"

namespace dul {

// Loads `path` with its `_base_` chain resolved and `_delete_` markers applied.
ConfigNode load_config(const std::string& path);

// Deep merge: maps merge key by key, anything else in `over` replaces what `base` had, and a
// map in `over` with `_delete_: true` replaces the base's map whole.
void merge_into(ConfigNode& base, const ConfigNode& over);

// Applies each "dotted.path=value" in order. Unknown keys are not detected here but by the
// schema validation that follows (the new nodes carry "command line (...)" as their source).
void apply_overrides(ConfigNode& root, const std::vector<std::string>& overrides);

// Whether an argument looks like an override ("key=value" with a dotted-path key).
bool is_override(const std::string& arg);

}  // namespace dul
