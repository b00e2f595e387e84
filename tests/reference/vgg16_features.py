"""Reference VGG-16 features for the perceptual loss's parity test.

Usage: vgg16_features.py OUT_DIR

Builds torchvision.models.vgg16() with random weights (fixed seed, nothing downloaded), and
writes to OUT_DIR:
  weights.safetensors  the features.* parameters, under torchvision's names
  io.safetensors       input [2, 3, 64, 64] in [-1, 1] and the relu1_2, relu2_2, relu3_3,
                       relu4_3 outputs after the loss's ImageNet normalisation
                       ((x + 1) / 2 - mean) / std
"""
import os
import sys

import torch
import torchvision

import st

TAPS = {"relu1_2": 3, "relu2_2": 8, "relu3_3": 15, "relu4_3": 22}


def main(out):
    torch.manual_seed(0)
    model = torchvision.models.vgg16().eval()  # weights=None: random init, no download
    feats = model.features
    weights = {k: v for k, v in model.state_dict().items() if k.startswith("features.")}
    st.save(os.path.join(out, "weights.safetensors"), weights)

    x = torch.rand(2, 3, 64, 64) * 2 - 1
    mean = torch.tensor([0.485, 0.456, 0.406]).view(1, 3, 1, 1)
    std = torch.tensor([0.229, 0.224, 0.225]).view(1, 3, 1, 1)
    h = ((x + 1) / 2 - mean) / std
    outputs = {"input": x}
    with torch.no_grad():
        for i, layer in enumerate(feats):
            h = layer(h)
            for name, idx in TAPS.items():
                if idx == i:
                    outputs[name] = h.clone()  # the ReLUs are in-place: copy the tap
            if i == max(TAPS.values()):
                break
    st.save(os.path.join(out, "io.safetensors"), outputs)


if __name__ == "__main__":
    main(sys.argv[1])
