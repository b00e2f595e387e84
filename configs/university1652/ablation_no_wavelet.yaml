# Ablation (Table III, "without wavelet loss"): without the stationary-wavelet detail loss. Eq. 19
# then weighs the two image terms left; naming swt there is an error at `dul config`.
_base_: full.yaml
run: {name: u1652_no_wavelet}
losses: {swt: none, uncertainty: {terms: [perceptual, mask]}}
