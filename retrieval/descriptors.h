// Descriptors (the method's retrieval representation):
//   query (UAV image):    the latent head's prediction z^_s at the fixed t*, through the readout
//   satellite image:      the VAE posterior mean mu_s (x scaling factor), through the same readout
// then L2-normalised. Readouts: flatten (the paper's), avgpool or GeM to a pool_size x pool_size
// grid. Optional flip test-time augmentation: the descriptor of the image plus that of its
// horizontal flip (the UAV image flipped with its priors; its prompt is the place's and stays),
// normalised. Batched on the model's device, with a progress bar.
#pragma once

#include <string>
#include <vector>

#include <torch/types.h>

#include "core/config/fields.h"
#include "datasets/items.h"
#include "datasets/sample_reader.h"
#include "modules/model.h"
#include "retrieval/eval_options.h"

namespace dul {

torch::Tensor apply_readout(const torch::Tensor& latent, const DescriptorOptions& o);  // [B, D], not normalised

struct DescriptorSet {
  torch::Tensor descriptors;  // [N x variants, D] float32 on the CPU, L2-normalised, item-major
  std::vector<int64_t> labels;
  std::vector<std::string> paths;
  // Descriptors per item (turns of its image, retrieval/turns.h): an item scores against another
  // by the best cosine over their variants' pairs.
  int64_t variants = 1;
  // The descriptor rows of these items, in order.
  torch::Tensor rows_of(const std::vector<int64_t>& items) const;
};

// What turns a batch into raw descriptors [B, D] (before normalisation): the method's model, or
// one of the baselines it is compared with (retrieval/baselines.h). Batches come on the CPU.
class Describer {
 public:
  virtual ~Describer() = default;
  virtual torch::Tensor drone(const DroneBatch& b) = 0;
  virtual torch::Tensor satellite(const SatelliteBatch& b) = 0;
  virtual bool needs_prompt() const { return false; }
  // drone() reads the item's visual prompt and nothing else of it (the prompt-only baselines): the
  // items of one place are then described once.
  virtual bool drone_reads_prompt_only() const { return false; }
  // Rows per item that drone() and satellite() return, item-major ([B x variants, D]).
  virtual int64_t drone_variants() const { return 1; }
  virtual int64_t satellite_variants() const { return 1; }
};

// Which input of the model a diagnostic blanks (to mid-grey, or marks the priors absent): what
// the model's retrieval owes to each input.
enum class InputAblation { None, Prompt, Priors, Uav };

// The method: z^_s at t* for UAV images, mu_s for satellites, through the readout.
class ModelDescriber : public Describer {
 public:
  ModelDescriber(DiffusionUavLoc model, DescriptorOptions o, InputAblation ablate = InputAblation::None);
  torch::Tensor drone(const DroneBatch& b) override;
  // With o.satellite_turns > 1: mu_s of each turn of the satellite (retrieval/turns.h).
  torch::Tensor satellite(const SatelliteBatch& b) override;
  bool needs_prompt() const override { return true; }
  int64_t satellite_variants() const override { return o_.satellite_turns; }

 private:
  DiffusionUavLoc model_;
  DescriptorOptions o_;
  torch::Device device_;
  InputAblation ablate_;
};

// Batched, with the options' flip TTA, normalised.
DescriptorSet drone_descriptors(Describer& d, const SampleReader& reader, const std::vector<DroneItem>& items,
                                const DescriptorOptions& o, const std::string& what = "query descriptors");
DescriptorSet satellite_descriptors(Describer& d, const SampleReader& reader, const std::vector<SatelliteItem>& items,
                                    const DescriptorOptions& o, const std::string& what = "satellite descriptors");
DescriptorSet drone_descriptors(DiffusionUavLoc& model, const SampleReader& reader, const std::vector<DroneItem>& items,
                                const DescriptorOptions& o, const std::string& what = "query descriptors");
DescriptorSet satellite_descriptors(DiffusionUavLoc& model, const SampleReader& reader,
                                    const std::vector<SatelliteItem>& items, const DescriptorOptions& o,
                                    const std::string& what = "satellite descriptors");

// Writes <prefix>.npy (float32 N x D), <prefix>_labels.npy (int64) and <prefix>_paths.txt.
void write_descriptor_set(const std::string& prefix, const DescriptorSet& s);

}  // namespace dul
