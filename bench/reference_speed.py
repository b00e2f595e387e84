"""The reference side of bench/reference_speed.sh: diffusers' ControlNetModel (SD-1.5's config)
with dul's weights, dul's latent head written in torch.nn, and peft's LoRA, timed as
bench/reference_speed_bench.cc times dul: forward, and one LoRA training step (AdamW).
usage: reference_speed.py DIR THREADS SECONDS   (DIR: what reference_speed_bench wrote)"""
import json
import statistics
import sys
import time

import torch
from diffusers import ControlNetModel
from peft import LoraConfig, get_peft_model
from safetensors.torch import load_file


class LatentHead(torch.nn.Module):
    """modules/heads.cc LatentHeadImpl: 1x1 in_proj, then per stage nearest x2, 3x3 conv, GroupNorm(8), SiLU; 3x3 out."""

    def __init__(self, cin=1280, width=256, ups=3, latent=4, groups=8):
        super().__init__()
        self.in_proj = torch.nn.Conv2d(cin, width, 1)
        self.stages = torch.nn.ModuleList(torch.nn.Conv2d(width, width, 3, padding=1) for _ in range(ups))
        self.norms = torch.nn.ModuleList(torch.nn.GroupNorm(groups, width) for _ in range(ups))
        self.out = torch.nn.Conv2d(width, latent, 3, padding=1)

    def forward(self, x):
        h = self.in_proj(x)
        for conv, norm in zip(self.stages, self.norms):
            h = torch.nn.functional.interpolate(h, scale_factor=2.0, mode="nearest")
            h = torch.nn.functional.silu(norm(conv(h)))
        return self.out(h)


def measure(fn, seconds, min_runs=3):
    """As bench_util's measure(): one warm-up, then until `seconds` have passed, at least min_runs."""
    fn()
    times, start = [], time.perf_counter()
    while len(times) < min_runs or time.perf_counter() - start < seconds:
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), min(times), len(times)


def main(d, threads, seconds):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    config = dict(block_out_channels=[320, 640, 1280, 1280], cross_attention_dim=768, attention_head_dim=8,
                  conditioning_embedding_out_channels=[16, 32, 96, 256])
    cn = ControlNetModel(**config)
    cn.load_state_dict(load_file(f"{d}/controlnet.safetensors"), strict=True)
    head = LatentHead()
    head.load_state_dict(load_file(f"{d}/head.safetensors"), strict=True)
    cn.eval()
    head.eval()
    x = load_file(f"{d}/inputs.safetensors")

    def mid():
        _, m = cn(x["sample"], x["timestep"], encoder_hidden_states=x["tokens"], controlnet_cond=x["cond"],
                  return_dict=False)
        return m

    # diffusers returns the mid residual (after the zero conv); dul's head reads the mid block's
    # output. Same shape and the same work but for one 1x1 conv of 1280 channels at 4 x 4.
    def forward():
        with torch.no_grad():
            head(mid())

    fwd, fwd_min, fwd_runs = measure(forward, seconds)
    cn.requires_grad_(False)
    peft_cn = get_peft_model(cn, LoraConfig(r=8, lora_alpha=8, target_modules=["to_q", "to_k", "to_v", "to_out.0"]))
    params = [p for p in peft_cn.parameters() if p.requires_grad] + list(head.parameters())
    opt = torch.optim.AdamW(params, lr=1e-4)

    def step():
        opt.zero_grad()
        _, m = peft_cn(x["sample"], x["timestep"], encoder_hidden_states=x["tokens"], controlnet_cond=x["cond"],
                       return_dict=False)
        head(m).pow(2).mean().backward()
        opt.step()

    st, st_min, st_runs = measure(step, seconds)
    attn = type(next(m for m in cn.modules() if hasattr(m, "processor")).processor).__name__
    out = {"threads": torch.get_num_threads(), "torch": torch.__version__, "attention_processor": attn,
           "forward_s": fwd, "forward_min_s": fwd_min, "forward_runs": fwd_runs,
           "lora_step_s": st, "lora_step_min_s": st_min, "lora_step_runs": st_runs,
           "trainable": sum(p.numel() for p in params)}
    json.dump(out, open(f"{d}/reference.json", "w"), indent=2)


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]), float(sys.argv[3]))
