# The demo's config (the tiny model on the synthetic world) with the paper's settings on top
# (configs/paper.yaml): the "paper" variant of experiments/ablation_fidelity.yaml.
_base_: [train.yaml, ../paper.yaml]
run: {name: demo_paper}
# Eq. 11: the heads read the ControlNet's outputs (its zero convs train here, as the demo's
# ControlNet does: no trained ControlNet exists for the demo world).
model:
  controlnet: {features: residuals}
