#!/usr/bin/python3
"""The gradient norms of a run (train.log_grad_norms), as a markdown table: per model part, the
median of its grad/<part> over windows of training steps. Usage: grad_norms_table.py RUN_DIR
[RUN_DIR ...] (several runs: one table each)."""
import json
import statistics
import sys
from pathlib import Path


def table(run: Path) -> str:
    rows = []
    for line in (run / "metrics.jsonl").read_text().splitlines():
        j = json.loads(line)
        if "terms" in j:
            rows.append((j["step"], {k[5:]: v for k, v in j["terms"].items() if k.startswith("grad/")}))
    if not rows or not rows[0][1]:
        return f"{run}: no grad/ terms (train.log_grad_norms off?)"
    last = rows[-1][0]
    edges = [0, last // 8, last // 4, last // 2, last]
    parts = sorted(rows[0][1])
    out = [f"{run} (median over the logged steps of each window)", "",
           "| part | " + " | ".join(f"steps {a + 1}-{b}" for a, b in zip(edges, edges[1:])) + " |",
           "|---|" + "---:|" * (len(edges) - 1)]
    for p in parts:
        cells = []
        for a, b in zip(edges, edges[1:]):
            v = [t[p] for s, t in rows if a < s <= b and p in t]
            cells.append(f"{statistics.median(v):.3g}" if v else "")
        out.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(out)


if __name__ == "__main__":
    print("\n\n".join(table(Path(r)) for r in sys.argv[1:]))
