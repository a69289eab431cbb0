#!/usr/bin/env python3
"""The real-data Table 1: label-free measures on the held-out real KITTI sweeps (drive 0005 pairs 120-152, the
22-sweep drive) of the simulated-world networks before and after self-supervised fine-tuning on real sweeps,
beside zero flow, ICP, the odometry and the network-free refinement. Seeds give mean +- standard error.

    scripts/real_kitti_table.py BEFORE_DIR RUNS_DIR [VARIANT_DIR] > table.md

BEFORE_DIR holds test-0005-before.json and test-22-before.json (the baselines and the models before fine-tuning);
RUNS_DIR the runs <init>-s<seed>/label-free/test-{0005,22}.json of scripts/real_kitti_test.sh; VARIANT_DIR the same
for the recipe with label-free moving-centred patches (data.patch_unexplained_share 0.5)."""
import glob
import json
import math
import os
import sys

before_dir, runs_dir = sys.argv[1], sys.argv[2]
variant_dir = sys.argv[3] if len(sys.argv) > 3 else None
sets = ["0005", "22"]


def measures(path):
    out = {}
    for m in json.load(open(path))["methods"]:
        lf = m["label_free"]
        out[m["name"]] = (lf["next_sweep_m"], lf.get("static_consistency_m", float("nan")))
    return out


before = {s: measures(os.path.join(before_dir, f"test-{s}-before.json")) for s in sets}


def find(table, start, clusters):
    for name, value in table.items():
        if name.startswith(start) and (("[refine clusters]" in name) == clusters):
            return value
    raise KeyError(start)


def fmt(values):
    if len(values) == 1:
        return f"{values[0]:.4f}"
    mean = sum(values) / len(values)
    se = math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1) / len(values))
    return f"{mean:.4f} ± {se:.5f}"


rows = []


def row(label, per_set):
    cells = []
    for s in sets:
        nexts = [v[0] for v in per_set[s]]
        statics = [v[1] for v in per_set[s]]
        cells += [fmt(nexts), fmt(statics)]
    rows.append(f"| {label} | " + " | ".join(cells) + " |")


for label, start in [("zero flow", "zero flow"), ("ICP (voxel 0.3 m)", "ICP rigid"), ("odometry", "odometry rigid")]:
    for clusters in (False, True):
        row(label + (" + clusters" if clusters else ""), {s: [find(before[s], start, clusters)] for s in sets})

inits = {"p8": ("models/flownet3d-kitti-residual-label-free.pt", "simulated label-free (p8)"),
         "gate": ("models/flownet3d-kitti-residual-gate.pt", "simulated supervised (gate)")}
def finished(folder, init):
    runs = sorted(glob.glob(os.path.join(folder, f"{init}-s*", "label-free", "test-0005.json")))
    return [os.path.dirname(r) for r in runs if os.path.exists(os.path.join(os.path.dirname(r), "test-22.json"))]


for init, (path, label) in inits.items():
    recipes = [("real self-supervised", finished(runs_dir, init))]
    if variant_dir:
        recipes.append(("real self-supervised, moving-centred patches", finished(variant_dir, init)))
    for clusters in (False, True):
        suffix = " + clusters" if clusters else ""
        row(f"{label}, no fine-tuning{suffix}", {s: [find(before[s], path, clusters)] for s in sets})
        for recipe, runs in recipes:
            if not runs:
                continue
            per_set = {s: [find(measures(os.path.join(r, f"test-{s}.json")), "runs/", clusters) for r in runs]
                       for s in sets}
            row(f"{label} + {recipe}, {len(runs)} seeds{suffix}", per_set)

print("| method (ego motion: voxel ICP) | 0005 next | 0005 static | 22-sweep next | 22-sweep static |")
print("| --- | --- | --- | --- | --- |")
print("\n".join(rows))
