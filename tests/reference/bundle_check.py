"""Reads two dul bundles of one checkpoint as a Python user would (numpy, no dul): one with
separate LoRA adapters, one merged. Merging the adapters by the README's recipe must give the
merged bundle's ControlNet weights. Usage: bundle_check.py SEPARATE_DIR MERGED_DIR"""
import json
import os
import sys

import numpy as np

import st


def main(sep, merged):
    info = json.load(open(os.path.join(sep, "bundle.json")))
    assert info["format"] == "dul-bundle-1" and info["lora"] == "separate", info
    base, _ = st.load(os.path.join(sep, "model.safetensors"))
    lora, _ = st.load(os.path.join(sep, "lora.safetensors"))
    want, meta = st.load(os.path.join(merged, "model.safetensors"))
    assert meta.get("lora") == "merged", meta
    s = info["lora_scale"]
    prefix = "base_model.model."
    layers = sorted(k[len(prefix):-len(".lora_A.weight")] for k in lora if k.endswith(".lora_A.weight"))
    assert layers, "no adapters"
    for layer in layers:
        A = lora[prefix + layer + ".lora_A.weight"].astype(np.float64)
        B = lora[prefix + layer + ".lora_B.weight"].astype(np.float64)
        W = base["controlnet." + layer + ".weight"].astype(np.float64)
        if W.ndim == 2:
            merged_w = W + s * (B @ A)
        else:
            merged_w = W + s * (B[:, :, 0, 0] @ A.reshape(A.shape[0], -1)).reshape(W.shape)
        err = np.abs(merged_w - want["controlnet." + layer + ".weight"]).max()
        assert err < 1e-5, (layer, err)
    # Everything else is the same tensor in both bundles.
    for k, v in base.items():
        if k.endswith(".weight") and k[len("controlnet."):-len(".weight")] in layers:
            continue
        assert k in want and np.array_equal(v, want[k]), k
    assert not any(k.startswith("pixel_decoder.") or k.startswith("vae.decoder.") for k in base)
    print("ok: %d adapted layers" % len(layers))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
