# Ablation: CLIP text tokens (77 x 768 per place) in place of the visual prompt. The tokens file
# comes from the recipe in docs/text_prompt.md.
_base_: full.yaml
run: {name: u1652_text_prompt}
data: {text_prompts: data/u1652/clip_text_tokens.safetensors}
model:
  text_prompt: {type: text_prompt}
