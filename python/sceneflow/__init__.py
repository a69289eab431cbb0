"""sceneflow: scene flow between LiDAR sweeps, over NumPy arrays.

The C++ library's stages, with the options and defaults of the `sceneflow` command-line tool:

    import sceneflow
    pair = sceneflow.read_pair("pair.npz")                       # or two (N, 3) arrays
    est = sceneflow.estimate_flow(pair, ground="ransac", ego_motion="icp", icp_voxel=0.3, refine="clusters")
    print(sceneflow.flow_metrics(est.flow, pair.flow))

Readers: read_cloud, read_pair, open_log (Argoverse 2, nuScenes, KITTI, folders of sweeps). Stages: ground_mask,
estimate_ego_motion, Odometry, Model, estimate_flow. Metrics: flow_metrics, three_way_epe, bucketed_epe.
Errors are sceneflow.Error (FileError, ConfigError) with the library's one-line messages; bad arrays raise
TypeError or ValueError naming the argument.
"""

from ._sceneflow import (  # noqa: F401
    ConfigError,
    Error,
    FileError,
    FlowEstimate,
    Log,
    Model,
    Odometry,
    Pair,
    PointCloud,
    __version__,
    bucketed_epe,
    estimate_ego_motion,
    estimate_flow,
    flow_metrics,
    get_num_threads,
    ground_mask,
    nuscenes_scenes,
    open_log,
    read_cloud,
    read_pair,
    set_num_threads,
    three_way_epe,
    write_cloud,
    write_pair,
)

__all__ = [
    "ConfigError", "Error", "FileError", "FlowEstimate", "Log", "Model", "Odometry", "Pair", "PointCloud",
    "__version__", "bucketed_epe", "estimate_ego_motion", "estimate_flow", "flow_metrics", "get_num_threads",
    "ground_mask", "nuscenes_scenes", "open_log", "read_cloud", "read_pair", "set_num_threads", "three_way_epe",
    "write_cloud", "write_pair",
]
