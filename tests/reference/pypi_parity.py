"""The reference side of the PyPI parity tests (tests/*/pypi_parity_test.cc, scripts/parity.sh):
diffusers, peft and tensorboard from PyPI load what dul wrote, run the same inputs, and write
their outputs for the C++ side to compare.

usage: pypi_parity.py CASE DIR [ARGS...]
  controlnet DIR           config.json, controlnet.safetensors, inputs.safetensors, lora.json,
                           lora.safetensors -> reference.safetensors (down.i, mid; lora.down.i,
                           lora.mid through peft; merged.<layer>.weight from merge_and_unload)
  from_unet DIR            a random SD-1.5 UNet2DConditionModel -> unet.safetensors, and
                           ControlNetModel.from_unet(unet) -> controlnet_from_unet.safetensors
  vae DIR                  vae.safetensors, inputs.safetensors -> reference.safetensors
  ddpm DIR                 inputs.safetensors -> reference.safetensors (DDPMScheduler.add_noise)
  peft_merge DIR BUNDLE    config.json, lora.json and a bundle of separate adapters ->
                           reference.safetensors: the state dict of merge_and_unload()
  tensorboard DIR EVENTS   EventAccumulator over the folder EVENTS -> DIR/tensorboard.json
                           (every scalar) and DIR/<image tag, / as _>.<step>.png (every image)
Exit 0 on success; anything the reference refuses (a strict load, an unknown key) raises.
"""
import json
import os
import sys

import torch
from safetensors.torch import load_file, save_file

LORA_PREFIX = "base_model.model."


def shake(model):
    """As tests/pypi_parity.h randomize(): constant tensors get 0.1 N(0, 1) added."""
    with torch.no_grad():
        for t in list(model.parameters()) + list(model.buffers()):
            if t.is_floating_point() and t.numel() and (t.max() - t.min()).item() == 0:
                t.add_(torch.randn_like(t) * 0.1)


def controlnet_outputs(model, x, prefix, out):
    with torch.no_grad():
        down, mid = model(x["sample"], x["timestep"], encoder_hidden_states=x["tokens"],
                          controlnet_cond=x["cond"], return_dict=False)
    for i, r in enumerate(down):
        out[f"{prefix}down.{i}"] = r
    out[f"{prefix}mid"] = mid


def with_peft(model, lora_json, lora_file):
    """peft's LoRA on `model` with the adapters dul saved (peft's own names)."""
    from peft import LoraConfig, get_peft_model, set_peft_model_state_dict

    spec = json.load(open(lora_json))
    config = LoraConfig(r=spec["r"], lora_alpha=spec["lora_alpha"], target_modules=spec["target_modules"],
                        lora_dropout=0.0, bias="none")
    peft_model = get_peft_model(model, config)
    adapters = load_file(lora_file)
    result = set_peft_model_state_dict(peft_model, adapters)
    assert not result.unexpected_keys, f"peft does not know {result.unexpected_keys[:4]}"
    missing = [k for k in result.missing_keys if "lora_" in k]
    assert not missing, f"adapters peft expects and dul did not write: {missing[:4]}"
    layers = sorted(k[len(LORA_PREFIX):-len(".lora_A.weight")] for k in adapters if k.endswith(".lora_A.weight"))
    return peft_model, layers


def case_controlnet(d):
    from diffusers import ControlNetModel

    model = ControlNetModel(**json.load(open(f"{d}/config.json")))
    model.load_state_dict(load_file(f"{d}/controlnet.safetensors"), strict=True)
    model.eval()
    x = load_file(f"{d}/inputs.safetensors")
    out = {}
    controlnet_outputs(model, x, "", out)
    peft_model, layers = with_peft(model, f"{d}/lora.json", f"{d}/lora.safetensors")
    controlnet_outputs(peft_model, x, "lora.", out)
    merged = peft_model.merge_and_unload().state_dict()
    for layer in layers:
        out[f"merged.{layer}.weight"] = merged[layer + ".weight"]
    save_file({k: v.contiguous() for k, v in out.items()}, f"{d}/reference.safetensors")


def case_from_unet(d):
    from diffusers import ControlNetModel, UNet2DConditionModel

    torch.manual_seed(0)
    # SD-1.5's UNet: diffusers' defaults but for the text encoder's width.
    unet = UNet2DConditionModel(sample_size=64, cross_attention_dim=768, attention_head_dim=8)
    shake(unet)
    save_file({k: v.contiguous() for k, v in unet.state_dict().items()}, f"{d}/unet.safetensors")
    controlnet = ControlNetModel.from_unet(unet)
    save_file({k: v.contiguous() for k, v in controlnet.state_dict().items()}, f"{d}/controlnet_from_unet.safetensors")


def case_vae(d):
    from diffusers import AutoencoderKL

    # SD-1.5's AutoencoderKL (its config.json's values).
    vae = AutoencoderKL(in_channels=3, out_channels=3, down_block_types=["DownEncoderBlock2D"] * 4,
                        up_block_types=["UpDecoderBlock2D"] * 4, block_out_channels=[128, 256, 512, 512],
                        layers_per_block=2, latent_channels=4, norm_num_groups=32, sample_size=512)
    vae.load_state_dict(load_file(f"{d}/vae.safetensors"), strict=True)
    vae.eval()
    image = load_file(f"{d}/inputs.safetensors")["image"]
    with torch.no_grad():
        posterior = vae.encode(image).latent_dist
        decoded = vae.decode(posterior.mean).sample
    sf = vae.config.scaling_factor
    save_file({"mean": posterior.mean.contiguous(), "logvar": posterior.logvar.contiguous(),
               "scaled_mean": (posterior.mean * sf).contiguous(), "decoded": decoded.contiguous(),
               "scaling_factor": torch.tensor(sf, dtype=torch.float64)}, f"{d}/reference.safetensors")


def case_ddpm(d):
    from diffusers import DDPMScheduler

    # SD-1.5's scheduler_config.json: scaled_linear betas from 0.00085 to 0.012 over 1000 steps.
    s = DDPMScheduler(num_train_timesteps=1000, beta_start=0.00085, beta_end=0.012, beta_schedule="scaled_linear")
    x = load_file(f"{d}/inputs.safetensors")
    noisy = s.add_noise(x["x0"], x["noise"], x["timestep"])
    save_file({"noisy": noisy.contiguous(), "alphas_cumprod": s.alphas_cumprod.float().contiguous(),
               "betas": s.betas.float().contiguous()}, f"{d}/reference.safetensors")


def case_peft_merge(d, bundle):
    from diffusers import ControlNetModel

    model = ControlNetModel(**json.load(open(f"{d}/config.json")))
    weights = load_file(os.path.join(bundle, "model.safetensors"))
    base = {k[len("controlnet."):]: v for k, v in weights.items() if k.startswith("controlnet.")}
    model.load_state_dict(base, strict=True)
    peft_model, _ = with_peft(model, f"{d}/lora.json", os.path.join(bundle, "lora.safetensors"))
    merged = peft_model.merge_and_unload().state_dict()
    save_file({k: v.contiguous() for k, v in merged.items()}, f"{d}/reference.safetensors")


def case_tensorboard(d, events):
    from tensorboard.backend.event_processing import event_accumulator as ea

    acc = ea.EventAccumulator(events, size_guidance={ea.SCALARS: 0, ea.IMAGES: 0})  # 0: keep every event
    acc.Reload()
    tags = acc.Tags()
    out = {"scalars": {}, "images": {}}
    for tag in tags["scalars"]:
        out["scalars"][tag] = [[e.step, e.value] for e in acc.Scalars(tag)]
    for tag in tags["images"]:
        rows = []
        for e in acc.Images(tag):
            name = f"{tag.replace('/', '_')}.{e.step}.png"
            with open(os.path.join(d, name), "wb") as f:
                f.write(e.encoded_image_string)
            rows.append([e.step, e.width, e.height, name])
        out["images"][tag] = rows
    with open(os.path.join(d, "tensorboard.json"), "w") as f:
        json.dump(out, f, indent=1)


CASES = {"controlnet": case_controlnet, "from_unet": case_from_unet, "vae": case_vae, "ddpm": case_ddpm,
         "peft_merge": case_peft_merge, "tensorboard": case_tensorboard}

if __name__ == "__main__":
    torch.set_grad_enabled(False)
    CASES[sys.argv[1]](*sys.argv[2:])
