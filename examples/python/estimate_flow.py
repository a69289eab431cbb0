#!/usr/bin/env python3
"""Scene flow of a pair with the label-free pipeline, through the Python module, and its metrics.

    estimate_flow.py PAIR.npz            a labelled pair file (e.g. from `sceneflow simulate`)
    estimate_flow.py SWEEP_T SWEEP_T1    two sweeps (.bin, .pcd.bin, .ply, .pcd, .npy): the flow only
"""
import sys

import numpy as np

import sceneflow

if len(sys.argv) not in (2, 3):
    sys.exit(__doc__)
if len(sys.argv) == 2:
    pair = sceneflow.read_pair(sys.argv[1])
else:
    pair = sceneflow.Pair(sceneflow.read_cloud(sys.argv[1]).xyz, sceneflow.read_cloud(sys.argv[2]).xyz)

estimate = sceneflow.estimate_flow(pair, ground="ransac", ego_motion="icp", icp_voxel=0.3, refine="clusters",
                                   cluster_max_points=1000)
print(f"{len(pair.pos1)} points, ego motion translation {np.round(estimate.ego_motion[:3, 3], 3)} m, "
      f"fit poor: {estimate.ego_fit['poor']}")
if pair.flow is not None:
    scored = ~estimate.ground
    for name, value in sceneflow.flow_metrics(estimate.flow, pair.flow, mask=scored).items():
        print(f"{name}: {value:.4f}" if isinstance(value, float) else f"{name}: {value}")
    three_way = sceneflow.three_way_epe(pair, estimate.flow)
    if three_way is not None:
        print(f"three-way EPE: {three_way['full']['epe_3way']:.4f} m")
