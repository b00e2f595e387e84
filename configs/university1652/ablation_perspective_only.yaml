# Ablation: every visual prompt from the perspective orthorectification (no reconstruction).
# Render its prompts into their own folder: dul render-dataset ... --config this file.
_base_: full.yaml
run: {name: u1652_perspective_only}
data: {prompts_root: data/u1652/prompts_perspective}
render: {_delete_: true, type: perspective}
