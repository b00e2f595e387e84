#include "losses/loss.h"

#include "core/error.h"

namespace dul {

torch::Tensor Loss::combine(const std::vector<std::pair<std::string, torch::Tensor>>&, LogValues&) {
  throw Error("this loss term is not a combiner");
}

}  // namespace dul
