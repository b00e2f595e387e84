// Inference bundles (`dul export`): what descriptors need, in one folder that C++ and Python
// users can load:
//
//   model.safetensors   the model's tensors under their module paths (vae.encoder.*,
//                       vae.quant_conv.*, controlnet.*, prompt_encoder.*, projector.*,
//                       cond_encoder.*, latent_head.*, noise.*); no pixel decoder, no VAE decoder
//   lora.safetensors    the LoRA adapters with peft names, unless merged into controlnet.*
//   config.yaml         the resolved experiment config
//   bundle.json         format, t*, readout, input sizes and normalisation, scaling factor
//   README.md           this layout and a Python snippet
#pragma once

#include <string>
#include <vector>

#include "experiments/experiment_config.h"
#include "modules/model.h"

namespace dul {

void export_bundle(DiffusionUavLoc& model, const ExperimentConfig& cfg, const std::string& resolved_yaml,
                   const std::string& out_dir, bool merge_lora);

struct LoadedBundle {
  ResolvedConfig config;
  DiffusionUavLoc model{nullptr};
};

// `overrides` apply on top of the bundle's config (data.root=... to point it at a dataset).
LoadedBundle load_bundle(const std::string& dir, const std::vector<std::string>& overrides = {});

}  // namespace dul
