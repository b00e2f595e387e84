// `--shard i/N` of priors and render-dataset: strict (no trailing text), 0 <= i < N <= 100000.
#pragma once

#include <cctype>
#include <string>
#include <utility>

#include "core/error.h"

namespace dul::apps {

inline std::pair<int, int> parse_shard(const std::string& text) {
  const size_t slash = text.find('/');
  auto number = [&](const std::string& s) {
    if (s.empty() || s.size() > 6) return -1;
    for (unsigned char c : s)
      if (!std::isdigit(c)) return -1;
    return std::stoi(s);
  };
  const int i = slash == std::string::npos ? -1 : number(text.substr(0, slash));
  const int n = slash == std::string::npos ? -1 : number(text.substr(slash + 1));
  if (i < 0 || n < 1 || n > 100000 || i >= n)
    throw ConfigError("--shard " + text + ": expected i/N with 0 <= i < N <= 100000 (e.g. 0/4)");
  return {i, n};
}

}  // namespace dul::apps
