// A tiny synthetic world with its visual prompts and priors, built once per test binary, and
// a training config over it.
#pragma once

#include <string>

namespace dul::test {

struct TinyWorld {
  std::string root, prompts, priors;
};

// Built on first use under $DUL_TEST_TMP (kept for the binary's lifetime).
const TinyWorld& tiny_world();

// A training config (YAML text) over the tiny world; tests change it with dotted overrides.
std::string tiny_train_config(const std::string& output_dir);

}  // namespace dul::test
