#!/usr/bin/env python3
"""The tables of docs/experiments/deskew.md from the JSON that scripts/deskew_experiment.sh writes.

    scripts/deskew_table.py [RESULTS_DIR]   (default: out/deskew)
"""
import json
import sys
from pathlib import Path

results = Path(sys.argv[1] if len(sys.argv) > 1 else "out/deskew")
NAMES = {
    "zero flow": "zero flow",
    "ICP rigid": "ICP",
    "ICP rigid [refine clusters]": "ICP + clusters",
    "oracle rigid (labels)": "exact ego motion (labels' rigid oracle)",
    "oracle rigid (labels) [refine clusters]": "exact ego motion + clusters",
    "models/flownet3d-kitti-residual-label-free.pt [ego icp]": "p8 under ICP",
    "models/flownet3d-kitti-residual-label-free.pt [ego icp] [refine clusters]": "p8 under ICP + clusters",
}
MODES = [("recorded", "rolling shutter, as recorded"), ("deskewed", "rolling shutter, `--deskew-flow`"),
         ("instantaneous", "instantaneous sweeps")]


def value(x):
    return "–" if x is None else f"{x:.4f}"


for split, title in [("front", "front 90°, 50 scenes"), ("360", "360°, 20 scenes")]:
    runs = {}
    for mode, _ in MODES:
        path = results / f"{split}-{mode}.json"
        if path.exists():
            runs[mode] = {m["name"]: m for m in json.loads(path.read_text())["methods"]}
    if not runs:
        continue
    print(f"\n**{title}** — EPE3D (m) / three-way EPE (m) / bucketed mean dynamic normalized EPE; s/pair of the "
          "deskewed run\n")
    print("| pipeline | " + " | ".join(label for mode, label in MODES if mode in runs) + " | ratio deskewed / recorded (EPE3D) | s/pair |")
    print("| --- " * (len(runs) + 3) + "|")
    for name, label in NAMES.items():
        cells = []
        for mode, _ in MODES:
            if mode not in runs:
                continue
            m = runs[mode].get(name)
            if m is None:
                cells.append("–")
                continue
            tw = m.get("three_way", {}).get("full", {}).get("epe_3way")
            dyn = m.get("bucketed", {}).get("mean_dynamic_normalized_epe")
            cells.append(f"{value(m['all']['per_point']['epe'])} / {value(tw)} / {value(dyn)}")
        ratio = "–"
        if "recorded" in runs and "deskewed" in runs and name in runs["recorded"]:
            ratio = f"{runs['deskewed'][name]['all']['per_point']['epe'] / runs['recorded'][name]['all']['per_point']['epe']:.2f}"
        seconds = runs.get("deskewed", {}).get(name, {}).get("seconds_per_pair")
        timing = "–" if seconds is None else f"{seconds:.2f}"
        print(f"| {label} | " + " | ".join(cells) + f" | {ratio} | {timing} |")
