#!/usr/bin/env python3
"""How often the training satellites were turned into their prompts' frames correctly: a run's
satellite_turns.json (datasets/prompt_registration.h) against the synthetic world's truth in each
prompt's sidecar (evaluation_only.frame_vs_truth.turn_deg; the prompt shows the world turned by
minus that angle). Prints the share within 10 and 20 degrees and the error's quantiles.

  scripts/check-registration.py RUN_DIR
"""
import json
import os
import sys


def main():
    run = sys.argv[1]
    turns = json.load(open(os.path.join(run, "satellite_turns.json")))
    errors = []
    for prompt, deg in turns.items():
        side = json.load(open(os.path.splitext(prompt)[0] + ".json"))
        truth = side.get("evaluation_only", {}).get("frame_vs_truth")
        if truth is None:
            continue
        want = -truth["turn_deg"]
        errors.append(abs((deg - want + 180) % 360 - 180))
    if not errors:
        sys.exit("no prompt with ground truth")
    errors.sort()
    n = len(errors)
    print(f"{n} training prompts: within 10 deg {100 * sum(e <= 10 for e in errors) / n:.1f}%, "
          f"within 20 deg {100 * sum(e <= 20 for e in errors) / n:.1f}%, "
          f"error median {errors[n // 2]:.1f}, 90% {errors[int(0.9 * (n - 1))]:.1f} deg")


if __name__ == "__main__":
    main()
