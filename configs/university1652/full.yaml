# The paper's method on University-1652 at 256 px input (full_512.yaml: 512 px), with the paper's
# settings from ../paper.yaml (docs/paper-fidelity.md); dul_improvements.yaml is dul's variant.
# Replace the paths below with yours: the official release, the prompts and priors you computed with
# `dul render-dataset` and `dul priors`, and the weights converted to safetensors (README,
# "Weights"). Every path is relative to the working directory.
_base_: [../base.yaml, ../paper.yaml]
run:
  name: u1652_full_256
  device: auto                 # CUDA when this LibTorch has it
data:
  type: university1652
  root: data/University-Release          # holds train/ and test/
  prompts_root: data/u1652/prompts       # dul render-dataset --dataset data/University-Release --out ...
  priors_root: data/u1652/priors         # dul priors --dataset data/University-Release --out ...
  val_places: 30                         # held-out training places for validation and dul select-t
  transform:
    drone: {size: 256, hflip: 0.5, jitter: {brightness: 0.2, contrast: 0.2, saturation: 0.1}}
    satellite: {size: 256}
    prompt: {size: 256}
priors:                                  # the paper's SAM 2 (r51) and Depth-Anything-v2 (r52), as TorchScript
  semantic: {type: torchscript, model: weights/sam2_amg.pt, semantic_output: instances}  # docs/priors.md, "SAM 2"
  depth: {type: torchscript, model: weights/depth_anything_v2_vits.pt, input_size: [518, 518]}
render:                                  # Sec. III-A's inpainting is LaMa (r71): scripts/export_lama.py
  finish: {inpaint: torchscript, inpaint_model: weights/big_lama.pt}
model:
  preset: sd15
  vae: {weights: weights/sd15_vae.safetensors}                  # diffusers AutoencoderKL
  # Frozen, with LoRA (Sec. III-C): a trained SD 1.5 ControlNet, whose 3-channel hint embedding
  # takes Eq. 10's C (the text names no checkpoint; a ControlNetModel file such as
  # control_v11p_sd15_canny). init_from_unet: weights/sd15_unet.safetensors instead builds it from
  # SD's UNet: then its condition embedding must train (docs/paper-fidelity.md, 3b).
  # Eq. 11: its outputs, the zero convs' residuals (diffusers' down_block_res_samples and
  # mid_block_res_sample), feed R_omega and the pixel decoder.
  controlnet: {weights: weights/sd15_controlnet.safetensors, features: residuals}
  prompt_encoder: {weights: weights/resnet18.safetensors}       # torchvision resnet18 (IMAGENET1K_V1)
  lora: {rank: 8, alpha: 8}
  noise: {t_star: 200}                    # dul select-t picks it on the held-out places
optim:
  type: adamw
  lr: 1.0e-4
  weight_decay: 1.0e-2
sched:
  type: cosine
  warmup_steps: 500
train:
  epochs: 20
  precision: fp16
  loader: {batch_size: 8, workers: 8}
losses:                                  # the other terms' settings: ../paper.yaml
  perceptual: {weights: weights/vgg16.safetensors}              # torchvision vgg16 (IMAGENET1K_V1)
hooks:
  - lr_schedule
  - {type: checkpoint, every_epochs: 1, keep_last: 3}
  - logger
  - tensorboard
  - timing
  - {type: validation, every_epochs: 1}
