#include "losses/loss.h"

#include "core/error.h"
#include "core/io/tensor_io.h"

namespace dul {

torch::Tensor Loss::combine(const std::vector<std::pair<std::string, torch::Tensor>>&, LogValues&) {
  throw Error("this loss term is not a combiner");
}

namespace {
void check_pair(const torch::Tensor& pred, const torch::Tensor& target, const char* term, const char* pred_name,
                const char* target_name, int64_t min_dim, int64_t max_dim) {
  if (!pred.defined())
    throw Error(std::string("loss '") + term + "' needs " + pred_name + ", which this model does not produce");
  if (!target.defined()) throw Error(std::string("loss '") + term + "' needs " + target_name);
  if (pred.dim() < min_dim || pred.dim() > max_dim)
    throw Error(std::string("loss '") + term + "': " + pred_name + " has shape " + shape_string(pred.sizes()) +
                ", expected " + (min_dim == max_dim ? std::to_string(min_dim) : std::to_string(min_dim) + "+") +
                " dimensions");
  if (pred.sizes() != target.sizes())
    throw Error(std::string("loss '") + term + "': " + pred_name + " " + shape_string(pred.sizes()) + " and " +
                target_name + " " + shape_string(target.sizes()) + " differ in shape");
}
}  // namespace

void check_image_pair(const LossInputs& in, const char* term, int64_t channels) {
  check_pair(in.pred_image, in.target_image, term, "pred_image", "target_image", 4, 4);
  if (channels > 0 && in.pred_image.size(1) != channels)
    throw Error(std::string("loss '") + term + "': images must have " + std::to_string(channels) + " channels, got " +
                shape_string(in.pred_image.sizes()));
}

void check_latent_pair(const LossInputs& in, const char* term) {
  check_pair(in.pred_latent, in.target_latent, term, "pred_latent", "target_latent", 2, 8);
}

}  // namespace dul
