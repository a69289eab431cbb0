#!/usr/bin/env python3
"""Markdown tables of the runs of scripts/train_real_kitti.sh: each run's wall time (from its log), chosen step
and validation curve (from <run>/label-free/log.jsonl).

    scripts/real_kitti_runs.py RUN_DIR..."""
import json
import os
import sys

runs = sys.argv[1:]
print("| run | init | seed | steps | compute (min) | chosen step | validation next / static there |")
print("| --- | --- | --- | --- | --- | --- | --- |")
curves = {}
for run in runs:
    base = os.path.basename(run.rstrip("/"))
    name = os.path.basename(os.path.dirname(run.rstrip("/"))) + "/" + base  # runs of two recipes share names
    config = json.load(open(os.path.join(run, "config.json")))
    seconds, last = 0.0, 0
    for line in open(os.path.join(run, "log.jsonl")):
        r = json.loads(line)
        if r.get("type") == "train":  # s_per_step averaged over the log_every steps since the last record
            seconds += r["s_per_step"] * (r["step"] - last)
            last = r["step"]
        elif r.get("type") == "start":
            last = r["step"]
    vals = [json.loads(l) for l in open(os.path.join(run, "label-free", "log.jsonl")) if '"val"' in l]
    curves[name] = vals
    chosen = open(os.path.join(run, "label-free", "chosen.txt")).read().strip() if os.path.exists(
        os.path.join(run, "label-free", "chosen.txt")) else ""
    row = next((v for v in vals if v["model"].split(" [")[0] == chosen), None)
    step = row["step"] if row else "–"
    there = f"{row['next']:.4f} / {row['static']:.4f}" if row else "–"
    print(f"| {name} | {base.split('-s')[0]} | {config['seed']} | {config['schedule']['steps']} | "
          f"{seconds / 60:.1f} | {step} | {there} |")
print()
steps = sorted({v["step"] for vals in curves.values() for v in vals})
print("| run | " + " | ".join(f"step {s}" for s in steps) + " |")
print("| --- | " + " | ".join("---" for _ in steps) + " |")
for name, vals in curves.items():
    by_step = {v["step"]: v for v in vals}
    cells = [f"{by_step[s]['next']:.4f} / {by_step[s]['static']:.4f}" if s in by_step else "–" for s in steps]
    print(f"| {name} | " + " | ".join(cells) + " |")
