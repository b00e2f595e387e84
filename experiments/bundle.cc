#include "experiments/bundle.h"

#include <filesystem>
#include <fstream>
#include <map>

#include <torch/torch.h>
#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/io/atomic_file.h"
#include "core/io/bounded_read.h"
#include "core/io/safetensors.h"
#include "core/io/tensor_checksums.h"
#include "core/io/tensor_io.h"
#include "core/registry/build_context.h"
#include "core/runtime/log.h"
#include "core/runtime/runtime.h"
#include "experiments/bundle_manifest.h"
#include "modules/weights.h"

namespace fs = std::filesystem;

namespace dul {

namespace {

bool needed_for_descriptors(const std::string& n) {
  return n.rfind("pixel_decoder.", 0) != 0 && n.rfind("vae.decoder.", 0) != 0 &&
         n.rfind("vae.post_quant_conv.", 0) != 0;
}

const char* kReadme = R"(# dul inference bundle

Everything the retrieval descriptors need, written by `dul export`.

- `model.safetensors`: tensors named by module path: `vae.encoder.*`, `vae.quant_conv.*`
  (the VAE posterior), `controlnet.*` (diffusers' ControlNetModel names), `prompt_encoder.*`
  (torchvision ResNet-18 names), `projector.*`, `cond_encoder.*`, `latent_head.*`,
  `noise.betas` / `noise.alphas_cumprod` (the DDPM schedule). No pixel decoder, no VAE decoder.
- `lora.safetensors` (when the adapters were not merged): peft names,
  `base_model.model.<controlnet layer>.lora_A.weight` / `lora_B.weight`. Merged, a layer's
  weight W becomes W + s B A with s = bundle.json's `lora_scale` (alpha / rank): for a Linear
  B @ A; for a convolution (B[:, :, 0, 0] @ A.flatten(1)).reshape(W.shape).
- `config.yaml`: the resolved experiment config; `bundle.json`: t*, the readout, input sizes
  and normalisation, the VAE scaling factor.

Descriptors: query = L2-normalised readout of the latent head's output for the UAV image noised
to t*; satellite = L2-normalised readout of the VAE posterior mean times the scaling factor.

    dul descriptors --bundle THIS_FOLDER --dataset ROOT --format university1652 --out DESCRIPTORS

In Python:

    from safetensors.torch import load_file
    tensors = load_file("model.safetensors")
    vae = {k[len("vae."):]: v for k, v in tensors.items() if k.startswith("vae.")}
    # diffusers: AutoencoderKL(...).load_state_dict(vae, strict=False)  (the decoder is absent)
)";

}  // namespace

void export_bundle(DiffusionUavLoc& model, const ExperimentConfig& cfg, const std::string& resolved_yaml,
                   const std::string& out_dir, bool merge_lora) {
  fs::create_directories(out_dir);
  const bool has_lora = model->lora != nullptr;
  // Merging in place and back would leave rounding in the weights: keep the originals.
  std::vector<std::pair<torch::Tensor, torch::Tensor>> originals;
  if (has_lora && merge_lora) {
    for (const auto& p : model->controlnet->parameters()) originals.emplace_back(p, p.detach().clone());
    model->lora->merge();
  }
  NamedTensors keep;
  for (auto& [n, t] : state_dict(*model))
    if (needed_for_descriptors(n) && !(has_lora && n.find(".lora_") != std::string::npos)) keep.emplace_back(n, t);
  save_safetensors((fs::path(out_dir) / "model.safetensors").string(), keep,
                   {{"format", kBundleFormat}, {"lora", has_lora ? (merge_lora ? "merged" : "separate") : "none"}});
  if (has_lora && !merge_lora) model->lora->save_adapter((fs::path(out_dir) / "lora.safetensors").string());
  if (has_lora && merge_lora) {
    model->lora->unmerge();
    torch::NoGradGuard ng;
    for (auto& [p, o] : originals) p.copy_(o);
  }
  write_file_atomic((fs::path(out_dir) / "config.yaml").string(), resolved_yaml);
  nlohmann::json b{
      {"format", kBundleFormat},
      {"lora", has_lora ? (merge_lora ? "merged" : "separate") : "none"},
      {"t_star", cfg.eval.descriptors.t_star >= 0 ? cfg.eval.descriptors.t_star : model->noise->options().t_star},
      {"readout", Field<Readout>::write(cfg.eval.descriptors.readout).text()},
      {"scaling_factor", model->vae->config().scaling_factor},
      {"image_range", "[-1, 1] (x / 127.5 - 1 with the default transform)"},
      {"prompt", model->text_prompt ? "text" : "visual"},
      {"prompt_tokens", model->text_prompt ? model->text_prompt->tokens() : model->projector->tokens()},
      {"token_dim", model->text_prompt ? model->text_prompt->dim() : model->projector->dim()},
      {"tensors", keep.size()}};
  if (has_lora) b["lora_scale"] = model->lora->spec().alpha / static_cast<double>(model->lora->spec().rank);
  // What a load verifies: each tensor file's tensors and bytes as written.
  for (const char* f : {"model.safetensors", "lora.safetensors"})
    if (std::string(f) == "model.safetensors" || (has_lora && !merge_lora))
      b["checksums"][f] = safetensors_checksums(SafetensorsFile::open((fs::path(out_dir) / f).string()));
  write_file_atomic((fs::path(out_dir) / "bundle.json").string(), b.dump(2) + "\n");
  write_file_atomic((fs::path(out_dir) / "README.md").string(), kReadme);
}

LoadedBundle load_bundle(const std::string& dir, const std::vector<std::string>& overrides) {
  const fs::path d(dir);
  if (!fs::exists(d / "bundle.json")) throw FormatError(dir + ": not a dul bundle (no bundle.json)");
  const std::string json_path = (d / "bundle.json").string();
  const BundleManifest man =
      parse_bundle_manifest(read_bounded_text(json_path, kMaxSidecarBytes, "bundle description"), json_path);
  const std::string lora = man.lora;
  // The weights file says how it was written; bundle.json must agree (merged weights read as
  // separate ones, or the reverse, would silently change every descriptor).
  {
    const SafetensorsFile f = SafetensorsFile::open((d / "model.safetensors").string());
    const auto it = f.metadata().find("lora");
    if (it != f.metadata().end() && it->second != lora)
      throw FormatError(json_path + ": key 'lora' is \"" + lora + "\" but model.safetensors was written with \"" +
                        it->second + "\"");
  }
  if (man.checksums.is_null())
    spdlog::warn("{}: a bundle from before bundles recorded their tensors' checksums; loaded unverified", json_path);
  else
    for (const char* f : {"model.safetensors", "lora.safetensors"})
      if (man.checksums.contains(f)) verify_safetensors_checksums((d / f).string(), man.checksums.at(f));
  std::vector<std::string> ov = {"model.pixel_decoder=none"};
  for (const char* k : {"vae", "controlnet", "prompt_encoder", "projector", "cond_encoder", "latent_head"})
    ov.push_back(std::string("model.") + k + ".weights=");  // the bundle holds them
  if (lora == "none" || lora == "merged") ov.push_back("model.lora=none");
  if (lora == "separate") ov.push_back("model.lora.weights=" + (d / "lora.safetensors").string());
  ov.push_back("model.controlnet.init_from_unet=");
  ov.insert(ov.end(), overrides.begin(), overrides.end());
  LoadedBundle out{resolve_experiment((d / "config.yaml").string(), ov), DiffusionUavLoc(nullptr)};
  const auto& desc = out.config.config.eval.descriptors;
  // The checks below compare bundle.json with config.yaml as exported; a user's own override of
  // t* or the readout is theirs to make.
  bool overridden = false;
  for (const auto& o : overrides)
    overridden = overridden || o.rfind("eval.descriptors.", 0) == 0 || o.rfind("model.noise.", 0) == 0 ||
                 o.rfind("eval.", 0) == 0;
  if (!overridden && man.readout != Field<Readout>::write(desc.readout).text())
    throw FormatError(json_path + ": key 'readout' is \"" + man.readout +
                      "\" but config.yaml's eval.descriptors.readout is \"" +
                      Field<Readout>::write(desc.readout).text() + "\"");
  BuildContext ctx;
  ctx.device = resolve_device(out.config.config.run.device).str();
  out.model = DiffusionUavLoc(out.config.config.model, ctx);
  // As export wrote it: the descriptors' own t*, else the noise module's.
  const int64_t t_want = desc.t_star >= 0 ? desc.t_star : out.model->noise->options().t_star;
  if (!overridden && man.t_star != t_want)
    throw FormatError(json_path + ": key 't_star' is " + std::to_string(man.t_star) +
                      " but config.yaml gives t* = " + std::to_string(t_want));
  LoadOptions lo;
  lo.strict = false;
  lo.prefix = "";
  const LoadReport r = load_weights(*out.model, (d / "model.safetensors").string(), lo);
  out.model->clear_prompt_cache();
  for (const auto& k : r.missing)
    if (needed_for_descriptors(k) && k.find(".lora_") == std::string::npos)
      throw FormatError((d / "model.safetensors").string() + ": the bundle lacks '" + k + "'");
  if (!r.mismatched.empty()) throw FormatError((d / "model.safetensors").string() + ": " + r.summary());
  for (const auto& [n, t] : state_dict(*out.model))
    if (t.is_floating_point() && !torch::isfinite(t).all().item<bool>())
      throw FormatError((d / "model.safetensors").string() + ": tensor '" + n + "' holds NaN or Inf");
  out.model->to(torch::Device(ctx.device));
  out.model->eval();
  spdlog::info("bundle {}: {} tensors loaded (LoRA {})", dir, r.loaded, lora);
  return out;
}

}  // namespace dul
