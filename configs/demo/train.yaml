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
    satellite: {size: 64}
    prompt: {size: 64}
model:
  preset: tiny
  # Without ImageNet weights (nothing is downloaded) a frozen random ResNet-18 gives the prompt
  # tokens little to work with; the demo trains it. With real weights it stays frozen.
  prompt_encoder: {trainable: true}
optim:
  type: adamw
  lr: 2.0e-3
  weight_decay: 1.0e-2
sched:
  type: cosine
  warmup_steps: 20
train:
  epochs: 6
  clip_grad_norm: 0.0        # the tiny model's gradients are small; clipping slowed it (measured)
  loader: {batch_size: 16, workers: 2}
hooks:
  - lr_schedule
  - {type: checkpoint, every_epochs: 1, every_steps: 0, keep_last: 2}
  - {type: logger, every_steps: 10}
  - tensorboard
  - timing
render:
  finish: {output_size: 128}   # the prompts enter the model at 64 px
