# Ablation: without the stationary-wavelet detail loss.
_base_: full.yaml
run: {name: u1652_no_wavelet}
losses: {swt: none}
