# The keys every run has. Experiment configs start with `_base_: ../base.yaml` (a path relative
# to the including file) and override only what differs. `dul config FILE` prints the resolved
# result with every default filled in; `dul config --schema root` documents each key.
# The defaults live in the C++ options: this file restates the ones worth a reason, and
# `Experiment.BaseYamlRestatesTheCppDefaultsAndNothingElse` keeps it equal to them.

run:
  name: default       # run folder: <output_dir>/<name>/<timestamp>/
  output_dir: runs
  seed: 0
  threads: 0          # 0: every core (Debian's LibTorch would otherwise start with one)
  device: auto        # auto | cpu | cuda | cuda:N
  dtype: float32
  log_level: info

optim:
  type: adamw
  lr: 1.0e-4
  weight_decay: 1.0e-2

sched:
  type: cosine
  warmup_steps: 0
  min_factor: 0.0

# Stage 1: the visual prompt (pseudo-satellite orthophoto) of a place. The paper gives b = 0.12,
# tau about Delta / 2, splats of about 2 px and the 20% crop, and no other value; each default
# says how it was chosen (configs/paper.yaml sets the rules the paper states, docs/paper-fidelity.md).
# Lengths are metres (COLMAP models are scaled so that the median camera height is assumed_altitude_m).
render:
  type: ortho_layered
  assumed_altitude_m: 150   # University-1652 flies 121.5-256 m; SUES-200 150-300 m
  ground_band_sigmas: 2     # b widened to 2 robust sigma of the ground's heights when larger (0: b as given)
  raster:
    roof_band_m: 1.0        # Delta: parapets and gable slopes stay inside; facades fall out
    tau_m: 0.0              # 0: tau = Delta / 2, as the method prescribes
    points_per_pixel: 4.0   # rho: 4 ground points per output pixel leave few holes after splatting
    min_resolution_m: 0.05  # r_min: finer than UAV reconstructions ever resolve
    max_resolution_m: 4.0   # r_max: coarser loses building outlines
    max_pixels: 4194304     # P_max = 2048 x 2048: bounds memory (the splat grid is s^2 larger)
    supersample: 2          # s: splat at twice the resolution, then Lanczos down
    min_hits: 2             # m_min: a roof pixel from a single point is treated as noise
    ground_band_m: 0.12     # b (metres); widened by ground_band_sigmas below for noisy reconstructions
  # Without dense stereo COLMAP's sparse points miss most of the ground: the holes they leave take
  # the ground plane's colour as the steepest registered view sees it, before inpainting (on the
  # four real sample places: cropped holes 47-76% -> 2-31%, docs/stage1.md). Not in the paper.
  ground_fill: true
  finish:
    inpaint: telea
    harmonize: mean_std     # towards the training satellites' Lab statistics (render-dataset)
    crop_fraction: 0.2      # the fixed 20% centre crop: the central 80% of each side is kept
    output_size: 256

# Structural priors (dul priors): one source per prior. The defaults need no model file and are
# weak; Depth-Anything-v2 and SAM come in as `torchscript` sources (docs/priors.md).
priors:
  edge: canny
  semantic: segment_classical
  depth: ground_plane

# The model: presets per component (tiny for tests and the demo, sd15 for the real shapes).
# The real benchmarks set model.preset: sd15 and the weights keys (configs/university1652/).
model:
  preset: tiny

# The training loop, the method's loss terms (learned uncertainty weights), and the hooks.
train:
  epochs: 1
  loader: {batch_size: 8, workers: 2}
  clip_grad_norm: 1.0
losses:
  perceptual: {}
  swt: {}
  mask: {}
  latent: {}
  uncertainty: {}
hooks:
  - lr_schedule
  - checkpoint
  - logger
  - tensorboard
  - timing
