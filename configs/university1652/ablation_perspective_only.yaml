# Ablation: every visual prompt from the perspective orthorectification (no reconstruction).
# Render its prompts into their own folder: dul render-dataset ... --config this file.
_base_: full.yaml
run: {name: u1652_perspective_only}
data: {prompts_root: data/u1652/prompts_perspective}
# The section is replaced whole (the layered renderer's keys do not apply); the finishing keeps
# the paper's mild harmonisation (../paper.yaml) and LaMa (full.yaml).
render: {_delete_: true, type: perspective, finish: {strength: 0.5, inpaint: torchscript, inpaint_model: weights/big_lama.pt}}
