#include "priors/prior_source.h"

#include <algorithm>

#include "core/prior_kinds.h"
#include "core/registry/build_context.h"

namespace dul {

int prior_kind(const BuildContext& ctx, const std::string& plugin, std::initializer_list<int> allowed) {
  const int kind = ctx.need<PriorKindWanted>().kind;
  if (std::find(allowed.begin(), allowed.end(), kind) == allowed.end()) {
    std::string can;
    for (int k : allowed) can += (can.empty() ? "" : ", ") + std::string(kPriorNames[static_cast<size_t>(k)]);
    throw ConfigError("prior source '" + plugin + "' cannot produce " + kPriorNames[static_cast<size_t>(kind)] +
                      " maps (it makes: " + can + ")");
  }
  return kind;
}

}  // namespace dul
