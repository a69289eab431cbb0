#!/usr/bin/env python3
"""The Python module's overhead: estimate_flow against the same pipeline run inside the library with no Python
between runs, on a simulated 120k-point 360° pair (the pair of benchmarks/refine_bench.cpp), both in this process.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/python_bench.py [SCENEFLOW] [REPEATS]

SCENEFLOW (default build/apps/sceneflow/sceneflow) simulates the pair. Run it on a quiet machine; it prints the
median seconds of each and their ratio, for the default label-free pipeline and the fast settings.
"""
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import sceneflow

binary = sys.argv[1] if len(sys.argv) > 1 else "build/apps/sceneflow/sceneflow"
repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 7

with tempfile.TemporaryDirectory() as tmp:
    config = os.path.join(tmp, "sim.json")
    with open(config, "w") as f:
        json.dump({"crop_fov_deg": 360, "sensor": {"azimuth_step_deg": 360.0 / 1875.0}}, f)
    subprocess.run([binary, "--quiet", "simulate", "--preset", "kitti-like", "--config", config, "--train", "0",
                    "--test", "1", "--seed", "2024", "--out", os.path.join(tmp, "sim")], check=True)
    pair = sceneflow.read_pair(os.path.join(tmp, "sim", "test", "000000.npz"))

# What a real log gives: no labels; ground by RANSAC.
pair = sceneflow.Pair(pair.pos1, pair.pos2)
print(f"pair: {len(pair.pos1)} + {len(pair.pos2)} points, {sceneflow.get_num_threads()} threads")
settings = {
    "default": {"ground": "ransac", "ego_motion": "icp", "refine": "clusters"},
    "fast": {"ground": "ransac", "ego_motion": "icp", "icp_voxel": 0.3, "refine": "clusters",
             "cluster_max_points": 1000},
}
print(f"{'settings':10} {'library (s)':>12} {'estimate_flow (s)':>18} {'ratio':>7}")
for name, options in settings.items():
    sceneflow.estimate_flow(pair, **options)  # warm-up
    library, python = [], []
    for _ in range(repeats):  # interleaved, so that a slow moment of the machine hits both
        library += sceneflow._sceneflow._pipeline_seconds(pair, repeats=1, **options)
        start = time.perf_counter()
        sceneflow.estimate_flow(pair, **options)
        python.append(time.perf_counter() - start)
    lib, py = statistics.median(library), statistics.median(python)
    print(f"{name:10} {lib:12.4f} {py:18.4f} {py / lib:7.3f}")
