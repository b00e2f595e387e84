#!/usr/bin/env bash
# A sheet to look at: for each real sample place (../shared/data/university1652-4k-sample), its
# most nadir registered view beside its prompt before (the cloud's holes inpainted alone, as
# until 2026-12-24: render.ground_fill=false render.finish.inpaint=telea) and after (the
# defaults), with the numbers from the sidecars: views registered, the groups COLMAP's matches
# make, holes before inpainting (cropped) and time. Writes WORK/sheet.html and WORK/sheet.md; the
# images stay in WORK (the sample's images are not copied into the project).
#   scripts/real-places-sheet.sh [WORK]     (default build/real-places-sheet)
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
shared=../shared/data/university1652-4k-sample
[[ -d $shared ]] || { echo "real-places-sheet: $shared not present" >&2; exit 2; }
work=$(realpath -m "${1:-build/real-places-sheet}")
for place in 00 01 02 03; do
  mkdir -p "$work/$place/views"
  # The folder holds satellite tiles s00..s09 beside the drone views 00..09: the views only.
  for k in 0 1 2 3 4 5 6 7 8 9; do ln -sf "$(realpath "$shared/$place/0$k.jpg")" "$work/$place/views/0$k.jpg"; done
  for state in before after; do
    overrides=()
    [[ $state == before ]] && overrides=(render.ground_fill=false render.finish.inpaint=telea)
    [[ -f $work/$place/$state.json ]] ||
      ./dul render --images "$work/$place/views" --out "$work/$place/$state.png" --work "$work/$place/${state}_work" \
        "${overrides[@]}" >/dev/null
  done
done
python3 - "$work" <<'PY'
import json, sys, os
work = sys.argv[1]
rows, cells = [], []
for place in ["00", "01", "02", "03"]:
    b = json.load(open(f"{work}/{place}/before.json"))
    a = json.load(open(f"{work}/{place}/after.json"))
    c = a.get("colmap", {})
    groups = "+".join(str(len(g)) for g in c.get("scene_groups", []))
    nadir = a.get("nadir_view", {}).get("image", "00.jpg")
    t = lambda s: s.get("timings_s", {}).get("total", 0)
    rows.append(f"| {place} | {c.get('registered')} of {c.get('views')} | {groups} | {nadir} | "
                f"{100 * b['hole_fraction_cropped']:.1f}% | {100 * a['hole_fraction_cropped']:.1f}% | {t(b):.1f} s / {t(a):.1f} s |")
    cells.append(f"<tr><td>{place}</td><td><img src='{place}/views/{nadir}' width=256></td>"
                 f"<td><img src='{place}/before.png' width=256></td><td><img src='{place}/after.png' width=256></td>"
                 f"<td>{rows[-1]}</td></tr>")
head = ("| place | registered | view groups | nadir-most view | holes before inpainting, before | after | time, before / after |\n"
        "|---|---:|---|---|---:|---:|---:|")
open(f"{work}/sheet.md", "w").write(head + "\n" + "\n".join(rows) + "\n")
open(f"{work}/sheet.html", "w").write("<html><body><table><tr><th>place</th><th>nadir-most view</th><th>before</th>"
                                      "<th>after</th><th>numbers</th></tr>" + "".join(cells) + "</table></body></html>\n")
print(head + "\n" + "\n".join(rows))
print(f"sheet: {work}/sheet.html")
PY
