# The keys every run has. Experiment configs start with `_base_: ../base.yaml` (a path relative
# to the including file) and override only what differs. `dul config FILE` prints the resolved
# result with every default filled in; `dul config --schema root` documents each key.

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
