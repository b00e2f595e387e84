#!/usr/bin/env python3
"""Writes the text-prompt ablation's tokens for a world without captions (the demo's synthetic world).

One tensor named "caption", [77, D] float32, read by every image (data.text_prompt_key: caption):
the stand-in for CLIP's last hidden state of one generic sentence ("a satellite image of a
place"), which says nothing about the place. The synthetic world has no text and no CLIP weights
can be fetched here, so its values are a fixed draw (unit variance per token, as CLIP's states are
after the ablation's adapter normalises them). Deterministic: the same file every time.

    scripts/generic-caption-tokens.py OUT.safetensors [--dim 64]     # 64: the tiny preset; 768: sd15
"""
import argparse
import json
import random
import struct


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("out")
    ap.add_argument("--dim", type=int, default=64)
    ap.add_argument("--tokens", type=int, default=77)
    a = ap.parse_args()
    rng = random.Random(1652)
    data = struct.pack("<%df" % (a.tokens * a.dim), *(rng.gauss(0.0, 1.0) for _ in range(a.tokens * a.dim)))
    header = json.dumps({"caption": {"dtype": "F32", "shape": [a.tokens, a.dim], "data_offsets": [0, len(data)]}},
                        separators=(",", ":")).encode()
    header += b" " * (-len(header) % 8)  # safetensors pads its header to 8 bytes
    with open(a.out, "wb") as f:
        f.write(struct.pack("<Q", len(header)) + header + data)


if __name__ == "__main__":
    main()
