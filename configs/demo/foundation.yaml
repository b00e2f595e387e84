# The foundation's demo job: the base keys with a faster optimizer setting.
_base_: ../base.yaml
run:
  name: demo
optim:
  type: adam
  lr: 0.05
  weight_decay: 0.0
sched:
  type: cosine
  warmup_steps: 10
