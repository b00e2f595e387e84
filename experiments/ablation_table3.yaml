# dul sweep experiments/ablation_table3.yaml: the paper's ablation table (Table III) on the demo's
# synthetic world in the demo's default condition (stage 1 from the cameras as a reconstruction
# gives them, docs/stage1.md), with the tiny model at the demo's budget; plus the paper's config
# (configs/demo/paper.yaml: configs/paper.yaml on the demo) against dul's. Run from the checkout's
# root (the caption tokens' path is relative). docs/paper-fidelity.md has the table beside the
# paper's numbers.
name: ablation_table3
config: builtin:configs/demo/train.yaml
synthetic_world: builtin:configs/synth/demo.yaml
output_dir: runs/sweeps
variants:
  - {name: all_components, note: "dul's demo config: every component"}
  - {name: perspective_only, overrides: [render._delete_=true, render.type=perspective], note: "(i) every prompt from the perspective orthorectification"}
  # (ii) The text prompt in place of the visual one. The world has no text and no CLIP can be
  # fetched: one generic caption's tokens for every image (scripts/generic-caption-tokens.py), the
  # reading in docs/text_prompt.md that carries nothing about the place. Without a visual prompt
  # there is no prompt frame to turn the satellite into: it stays north-up.
  - name: text_prompt
    overrides: [model.text_prompt=text_prompt, data.text_prompts=configs/demo/generic_caption_77x64.safetensors,
                data.text_prompt_key=caption, data.transform.satellite_to_prompt_turns=0]
    note: "(ii) one generic caption's tokens in place of the visual prompt"
  - {name: no_wavelet, overrides: [losses.swt=none], note: "(iii) without the stationary-wavelet detail loss"}
  - {name: paper, config: builtin:configs/demo/paper.yaml, note: "the paper's settings (configs/paper.yaml), stage 1 and stage 2"}
  # Sec. III-A's "for each oblique UAV image": each image's own prompt, the place's reconstruction
  # over that image's footprint (render.per_image), against the place's one prompt.
  - {name: per_image_prompts, overrides: [render.per_image=true, data.prompts_per_image=true], note: "one prompt per UAV image (render.per_image)"}
  - {name: paper_stage2, config: builtin:configs/demo/paper.yaml, overrides: [render.plane.lower_fraction=0.5, render.plane.up_from=cameras, render.center=auto, render.ground_band_sigmas=2, render.finish.strength=1.0],
     note: "the paper's stage 2 on dul's stage-1 prompts"}
  # The paper's decisions one at a time on dul's demo config (docs/paper-fidelity.md, section 5b):
  # each variant changes one thing that configs/paper.yaml changes, so the paper config's collapse
  # is split into its parts. Stage 2 first (they reuse all_components' prompts and stand-ins).
  - {name: paper_projector, overrides: [model.projector.kind=mlp, model.projector.tokens=77], note: "Eq. 7: 77 tokens from the prompt's global feature (MLP projector)"}
  - {name: paper_readout, overrides: [model.controlnet.features=residuals], note: "Eq. 11: the heads read the ControlNet's residual outputs"}
  - {name: paper_cond_3ch, overrides: [model.cond_encoder.presence_planes=false], note: "Eq. 9-10: g_theta on M's 3 channels, no presence planes"}
  - {name: paper_latent_mse, overrides: [losses.latent.kind=mse], note: "R_omega trained by regression onto the satellite's posterior mean (configs/paper.yaml's reading)"}
  # Stage 1's decisions: each renders its own prompts.
  - {name: paper_center_bbox, overrides: [render.center=bbox], note: "Eq. 3: the orthophoto framed on the cloud's bounding box"}
  - {name: paper_plane_fit, overrides: [render.plane.lower_fraction=1.0, render.plane.up_from=heights], note: "Eq. 1-2: RANSAC on the whole cloud, the normal flipped by the heights"}
  - {name: paper_band_finish, overrides: [render.ground_band_sigmas=0, render.finish.strength=0.5], note: "the ground band b = 0.12 as given, mild harmonisation at half strength"}
chart: drone->satellite/R@1
