# `dul demo`: the tiny model on the demo's synthetic world (configs/synth/demo.yaml). The demo
# sets data.root, data.prompts_root, data.priors_root and run.output_dir from its --out; after
# a `dul demo`, `dul train builtin:configs/demo/train.yaml` trains on the same data.
_base_: ../base.yaml
run:
  name: demo
  seed: 0
data:
  type: university1652
  root: runs/demo/world            # where `dul demo` (default --out) puts them
  prompts_root: runs/demo/prompts
  priors_root: runs/demo/priors
  transform:
    drone: {size: 64}
    # Training pairs turn by 0, 90, 180 or 270 degrees, the prompt with its satellite (both are
    # north-up views of the same ground, so they stay registered; the UAV image is the same view
    # of the turned world). Measured (docs/demo-findings.md), D->S / S->D R@1 without -> with:
    # seed 0 81.60 / 83.33 -> 90.97 / 100.00, seed 1 99.65 / 100.00 -> 98.26 / 100.00, seed 2
    # 72.92 / 79.17 -> 87.15 / 91.67.
    satellite: {size: 64, rot90: 0.75, hflip: 0.5}
    prompt_follows_satellite: true
    # Stage 1's prompts lie in a reconstruction's own frame (docs/stage1.md): each training
    # satellite is first turned into its prompt's frame, the best of 72 turns (5 degrees) by the
    # pixels, so the model predicts the satellite as the prompt sees it; retrieval then meets
    # each satellite at the best of eval.descriptors.satellite_turns below.
    satellite_to_prompt_turns: 72
    # Half of them are mirrored too: the satellite and the prompt, and the UAV image left-right
    # with its priors (the mirrored world's view). Seed 0, same machine and build, D->S / S->D
    # R@1: 95.83 / 95.83 with the turns alone, 97.92 / 100.00 with the mirrors too.
    drone_mirrors_with_satellite: true
    # 128 px: the ResNet-18 (stride 32) gives a 4x4 map, the grid of the ControlNet's mid feature
    # below (at 64 px: 2x2, and its pre-training probe reached 66.67 held-out R@1 against 79.17).
    prompt: {size: 128}
model:
  preset: tiny
  # One token per cell of the prompt's 4x4 feature map, with its position code (plus the global
  # token), in place of learned queries: the ControlNet's queries carry the same codes and so
  # find their own cell. With the mid feature on the same 4x4 grid (block_out below), measured on
  # seed 0 (docs/demo-findings.md): R@1 59.38 / 70.83 against 38.54 / 45.83 with the query
  # projector, 64 px prompts and the preset's three levels; either change alone was worse.
  projector: {kind: spatial}
  # The prompt encoder stays frozen, as with ImageNet weights: its stand-in (prompt_encoder_pretrain
  # below) takes their place. Measured with a 300-step stand-in: drone->satellite /
  # satellite->drone R@1 22.57 / 25.00 frozen against 20.14 / 20.83 when it trained on with the
  # method (it memorised the places); 600 steps gave 35.42 / 29.17 frozen.
  prompt_encoder: {trainable: false}
  # Nor SD weights: a frozen random ControlNet is no prior worth keeping, and with only its LoRA
  # adapters training the model stayed near the untrained one (measured: drone->satellite R@1
  # 10.42 against 20.14 with it trained at a quarter of the lr; 13.19 at half).
  # query_positions: position codes on the cross-attention queries. The prediction lies in the
  # satellite's frame, the UAV features do not: with the codes each query can look up its own
  # place in the prompt (measured, 120 places: 25.35 / 45.83 R@1 against 16.67 / 29.17 at 180
  # steps, 38.19 / 66.67 against 36.46 / 45.83 at 270).
  # block_out: two levels (8x8 with cross-attention, 4x4), so the mid feature, which the latent
  # head reads, lies on the prompt map's 4x4 grid; the preset's three end at 2x2.
  controlnet: {trainable: true, query_positions: true, block_out: [32, 64]}
  lr_scale: {controlnet: 0.25}
optim:
  type: adamw
  lr: 2.0e-3
  weight_decay: 1.0e-2
sched:
  type: cosine
  warmup_steps: 20
train:
  # 720 steps over the 120 training places' 1440 pairs. Measured (docs/demo-findings.md), R@1
  # drone->satellite / satellite->drone, seed 0: without the turns above 76.39 / 75.00 at 4
  # epochs, 81.60 / 83.33 at 6, 70.49 / 87.50 at 8; with them 90.97 / 100.00 at 6, 95.83 /
  # 100.00 at 8. 8 epochs keep the demo within 15 minutes on a fresh 2-core machine.
  epochs: 8
  clip_grad_norm: 0.0        # the tiny model's gradients are small; clipping slowed it (measured)
  log_grad_norms: true       # grad/<part> in metrics.jsonl (docs/demo-findings.md)
  loader: {batch_size: 16, workers: 2}
# The VGG-16 here is random (no ImageNet weights): its deeper taps carried ~1e-5 of the loss
# (relu3_3 3.5e-4, relu4_3 2e-5 against relu1_2 0.033) and cost 0.35 s of a 1.25 s step.
# Measured with relu1_2 alone: 38.19 / 66.67 against 37.50 / 66.67 with relu1_2 and relu2_2.
losses:
  perceptual: {layers: [relu1_2]}
hooks:
  - lr_schedule
  - {type: checkpoint, every_epochs: 1, every_steps: 0, keep_last: 2}
  - {type: logger, every_steps: 10}
  - tensorboard
  - timing
eval:
  descriptors:
    satellite_turns: 24   # 15 degrees apart: a prompt's unknown turn is at most 7.5 degrees from one
render:
  # A reconstruction's scale comes from the flight's altitude, which the benchmarks do not give
  # per place: the demo assumes the flight plan's nominal median (90 m: orbits at 110, 90 and 70
  # m); each place's true altitude is off by its own factor (configs/synth/demo.yaml).
  assumed_altitude_m: 90
  # The demo's depth fusion leaves about 1% holes; the ground fill (base.yaml) is for clouds that
  # leave many. Off here so that the README's demo figures stand as measured; on, seed 0's
  # result is in docs/stage1.md ("The ground fill").
  ground_fill: false
  finish: {output_size: 128}   # the size the prompts enter the model at (data.transform.prompt)
# No SD weights here: the VAE is first trained on the world's training images as SD's was
# (experiments/stand_in_weights.h), then frozen. With a random frozen VAE the latents that both
# descriptors live in retrieved worse than raw pixels, and the trained model stayed at chance.
vae_pretrain:
  steps: 200
  batch_size: 16
# Nor ImageNet weights: the ResNet-18 learns that VAE's latent of the training satellites and
# prompts (experiments/stand_in_weights.h), then stays frozen. 1200 steps fitted better (MSE
# 0.024 against 0.065) but retrieved no better (28.12 / 29.17).
prompt_encoder_pretrain:
  steps: 600
