# The paper's method where the paper's text speaks (../shared/docs/paper/DiffusionUavLoc.tex): a
# fragment that the paper's configs (configs/university1652/, configs/sues200/) take as their
# second `_base_`, after base.yaml. docs/paper-fidelity.md sets every equation (1-19) and
# statement of the text beside the key that implements it. Model files (LaMa, SAM 2, SD) are named
# in university1652/full.yaml, so that this fragment also runs on the demo's world
# (configs/demo/paper.yaml). dul's own changes stay available as named options
# (configs/university1652/dul_improvements.yaml).
model:
  # Eq. 7: H = P(E(I_prompt)) in R^{77 x 768}, the tokens from the prompt encoder's global feature.
  projector: {kind: mlp, tokens: 77}
  # Eq. 9-10: g_theta maps M = [M_c, M_s, M_d] (3 channels) to C (3 channels); dul's extra
  # presence planes are off.
  cond_encoder: {presence_planes: false}
  # Eq. 11's features, the ControlNet's outputs (controlnet.features: residuals), are set beside
  # the ControlNet checkpoint that makes them mean something: university1652/full.yaml, and
  # demo/paper.yaml, whose ControlNet trains.
losses:
  # Eq. 19's three image terms (their settings: base.yaml), named here too so that this fragment
  # resolves on its own.
  perceptual: {}
  mask: {}
  # Eq. 17 emphasises the finest levels (j = 1-2). Haar detail coefficients grow with the level:
  # on University-1652's satellite tiles at 256 px (scripts/swt_level_scale.py), mean |detail| is
  # 1 : 2.25 : 4.94 for levels 1 : 2 : 3, and for the error of a blurred prediction 1 : 1.8-2.1 :
  # 1.9-3.4. These weights make levels 1 and 2 count alike and level 3 about half as much.
  swt: {levels: 3, level_weights: [1.0, 0.5, 0.1]}
  # The text trains R_omega "for VAE-space alignment" but gives no term that reaches it (Eq. 19's
  # three compare pixels): its plainest reading, a regression of the predicted latent onto the
  # satellite's VAE posterior mean, with a fixed weight outside Eq. 19 (docs/paper-fidelity.md,
  # "Where the text cannot work as written", has the measured alternatives).
  latent: {kind: mse, weight: 1.0}
  # Eq. 19: exp(-s_i) L_i + s_i over exactly the three image terms.
  uncertainty: {terms: [perceptual, swt, mask]}
render:
  # Sec. III-A: COLMAP's sparse and dense reconstructions. Without a CUDA COLMAP dense stereo
  # cannot run: `on` warns and goes on from the sparse model and the depth priors.
  colmap: {dense: "on"}
  plane:
    # Eq. 1: RANSAC on the point set (dul's base fits on its lower half); Eq. 2: the normal
    # flipped when the height distribution points down (dul's base asks the cameras).
    lower_fraction: 1.0
    up_from: heights
  # Eq. 3: pixels counted from the bounding box's origin (u_min, v_min): the cloud's box frames the
  # orthophoto (dul's base centres a square on the cameras' look-at point).
  center: bbox
  # The ground band is b = 0.12 as the paper gives it; dul widens it on noisy reconstructions
  # (ground_band_sigmas: 2, base.yaml), which the paper does not describe.
  ground_band_sigmas: 0
  # Sec. III-A fills what the cloud leaves by inpainting alone (dul's base first fills it from the
  # views' ground plane, ground_fill).
  ground_fill: false
  # "Mild" style harmonisation: half-way between the rendered colours and the full Lab mean/std
  # transfer (the paper gives no strength).
  finish: {strength: 0.5}
