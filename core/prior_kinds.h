// The three structural priors, in channel order, shared by the prior sources, the dataset
// loaders and the model's condition encoder.
#pragma once

#include <array>

namespace dul {

enum PriorKind { kPriorEdge = 0, kPriorSemantic = 1, kPriorDepth = 2 };
constexpr std::array<const char*, 3> kPriorNames = {"edge", "semantic", "depth"};

}  // namespace dul
