# dul's departures from the paper, each in docs/paper-fidelity.md: the paper's method (full.yaml)
# with the query projector over the prompt's feature map, g_theta told which priors are present,
# the latent term weighed by uncertainty with the others, InfoNCE for it, equal wavelet level
# weights; stage 1 framed on the cameras' look-at point, its plane fitted on the cloud's lower
# half and turned up by the cameras, the ground band widened on noisy reconstructions, the cloud's
# holes filled from the views' ground plane, full harmonisation.
# experiments/ablation_university1652.yaml runs it beside full.yaml.
_base_: full.yaml
run: {name: u1652_dul_improvements}
model:
  projector: {kind: query}
  cond_encoder: {presence_planes: true}
  controlnet: {features: hidden}
losses:
  swt: {level_weights: []}
  latent: {kind: infonce}
  uncertainty: {terms: []}
render:
  plane: {lower_fraction: 0.5, up_from: cameras}
  center: auto
  ground_band_sigmas: 2
  ground_fill: true
  finish: {strength: 1.0}
