# dul sweep experiments/ablation_synthetic.yaml: the ablation on the demo's synthetic world, with
# the tiny model; it makes its own data (as dul demo does) and runs here on 2 cores. The last two
# variants compare the latent alignment losses (losses/latent.cc's default comes from them).
name: ablation_synthetic
config: builtin:configs/demo/train.yaml
synthetic_world: builtin:configs/synth/demo.yaml
output_dir: runs/sweeps
variants:
  - {name: full, note: "the method (tiny), latent loss InfoNCE"}
  - {name: perspective_only, overrides: [render._delete_=true, render.type=perspective], note: "prompts from the perspective fallback only"}
  - {name: no_wavelet, overrides: [losses.swt=none], note: "without the SWT detail loss"}
  - {name: no_query_positions, overrides: [model.controlnet.query_positions=false], note: "no position codes on the cross-attention queries"}
  - {name: latent_mse, overrides: [losses.latent.kind=mse], note: "latent loss MSE"}
  - {name: latent_cosine, overrides: [losses.latent.kind=cosine], note: "latent loss cosine"}
chart: drone->satellite/R@1
