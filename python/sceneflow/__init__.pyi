"""Type stubs of sceneflow (the extension module sceneflow._sceneflow). estimate_flow's keyword defaults are those of
`sceneflow infer`; a test compares them with the tool's --help."""

from typing import Any, Iterator, Literal, Optional, Sequence, Tuple, Union

import numpy as np
import numpy.typing as npt

__version__: str

Points = npt.NDArray[Union[np.float32, np.float64]]  # (N, 3) or (N, >= 3); the first three columns are used
Matrix4 = npt.NDArray[np.float64]  # (4, 4)

class Error(RuntimeError):
    """The library's errors: one line naming the file, option or key."""

class FileError(Error):
    """A file that cannot be read or written, or holds what it should not."""

class ConfigError(Error):
    """An option or config key with a bad value."""

def set_num_threads(threads: int) -> None:
    """Compute threads of the library (LibTorch and the registration's OpenMP loops)."""

def get_num_threads() -> int: ...

class PointCloud:
    """A sweep."""

    @property
    def xyz(self) -> npt.NDArray[np.float32]:
        """(N, 3) float32, a read-only view."""
    @property
    def fields(self) -> dict[str, npt.NDArray[np.float32]]:
        """Per-point fields by name (intensity, ring, time, ...)."""
    def __len__(self) -> int: ...

def read_cloud(path: str, drop_non_finite: bool = False) -> PointCloud:
    """Read a sweep: .bin, .pcd.bin, .ply, .pcd, .npy, each also .zst-compressed."""

def write_cloud(path: str, xyz: Points, fields: Optional[dict[str, npt.ArrayLike]] = None) -> None:
    """Write a sweep; the format follows the extension (.bin, .pcd.bin, .ply, .pcd, .npy)."""

class Pair:
    """Two consecutive sweeps and what is known about them."""

    def __init__(
        self,
        pos1: Points,
        pos2: Points,
        flow: Optional[Points] = None,
        ego_motion: Optional[Matrix4] = None,
        dt: Optional[float] = None,
        labels: Optional[dict[str, npt.ArrayLike]] = None,
        labels2: Optional[dict[str, npt.ArrayLike]] = None,
    ) -> None: ...
    @property
    def pos1(self) -> npt.NDArray[np.float32]: ...
    @property
    def pos2(self) -> npt.NDArray[np.float32]: ...
    @property
    def flow(self) -> Optional[npt.NDArray[np.float32]]:
        """Ground-truth flow (N1, 3), or None."""
    @property
    def ego_motion(self) -> Optional[Matrix4]:
        """4x4 map of frame-1 to frame-2 sensor coordinates, or None."""
    @property
    def dt(self) -> Optional[float]: ...
    @property
    def labels(self) -> dict[str, npt.NDArray[np.int32]]:
        """Per point of frame 1: ground, valid, foreground, object_id, class, av2_category, ..."""
    @property
    def labels2(self) -> dict[str, npt.NDArray[np.int32]]: ...
    @property
    def estimates(self) -> dict[str, npt.NDArray[np.float32]]:
        """Flows another method stored with the pair (est_flow of the Argoverse 2 exports)."""

def read_pair(path: str, drop_non_finite: bool = False) -> Pair:
    """Read a pair file: FlowNet3D KITTI or FlyingThings3D .npz, the Argoverse 2 export pair.npz (.zst too)."""

def write_pair(path: str, pair: Pair) -> None:
    """Write a pair file in the FlowNet3D KITTI layout (.npz)."""

class Log:
    """A driving log: its sweeps in time order; indexing and iteration give the pairs of consecutive sweeps."""

    def __len__(self) -> int: ...
    def __getitem__(self, i: int) -> Pair: ...
    def __iter__(self) -> Iterator[Pair]: ...
    def sweep(self, i: int) -> PointCloud: ...
    @property
    def num_sweeps(self) -> int: ...
    @property
    def names(self) -> list[str]: ...
    @property
    def poses(self) -> list[Optional[Matrix4]]:
        """World-from-sensor pose of each sweep, or None."""
    @property
    def format(self) -> str: ...
    @property
    def has_poses(self) -> bool: ...
    @property
    def notes(self) -> list[str]: ...

def open_log(
    path: str,
    format: Optional[Literal["av2", "nuscenes", "kitti", "sweeps"]] = None,
    scene: Optional[str] = None,
    drop_non_finite: bool = False,
) -> Log:
    """Open an Argoverse 2 log, a nuScenes dataroot (scene= names one of several), a KITTI odometry sequence or
    raw drive, or a folder of sweeps (format='sweeps')."""

def nuscenes_scenes(dataroot: str) -> list[str]: ...

def ground_mask(
    points: Points, method: Literal["ransac", "height", "none"] = "ransac", height_threshold: float = -1.4
) -> npt.NDArray[np.bool_]:
    """Per point, True where it is ground."""

def estimate_ego_motion(
    pc1: Points,
    pc2: Points,
    ground: str = "ransac",
    height_threshold: float = -1.4,
    icp_metric: Literal["point-to-plane", "point-to-point"] = "point-to-plane",
    icp_voxel: float = 0.0,
    icp_search: float = 4.0,
) -> Tuple[Matrix4, Optional[dict[str, Any]]]:
    """The sensor's motion by ICP of the non-ground points, and its fit (inlier_share, rmse_m, constraint_xyz,
    weakest_constraint, registered_points, poor, why)."""

class Odometry:
    """Sequence odometry: each sweep registered onto a local map of the sweeps before it."""

    def __init__(
        self,
        voxel_size: float = 1.0,
        source_voxel: float = 1.5,
        max_range: float = 100.0,
        min_range: float = 2.0,
        deskew: bool = False,
    ) -> None: ...
    def register(self, points: Points) -> Matrix4:
        """Register the next sweep; returns its world-from-sensor pose (the first sweep is the world)."""
    @property
    def poses(self) -> list[Matrix4]: ...

class Model:
    """A FlowNet3D model file."""

    path: str
    def __init__(self, path: str) -> None: ...

class FlowEstimate:
    @property
    def flow(self) -> npt.NDArray[np.float32]:
        """(N1, 3) metres per pair: p + flow is the point at t+1 in frame t+1's sensor frame."""
    @property
    def ego_motion(self) -> Optional[Matrix4]: ...
    @property
    def ego_fit(self) -> Optional[dict[str, Any]]: ...
    @property
    def ground(self) -> npt.NDArray[np.bool_]: ...
    @property
    def from_network(self) -> npt.NDArray[np.bool_]:
        """True where the network gave the flow itself (all False without a model)."""

def estimate_flow(
    pc1: Union[Points, Pair],
    pc2: Optional[Points] = None,
    model: Optional[Model] = None,
    dt: Optional[float] = None,
    *,
    ground: Literal["none", "height", "ransac", "labels", "map"] = "none",
    height_threshold: float = -1.4,
    ground_flow: Literal["rigid", "zero"] = "rigid",
    ego_motion: Union[Literal["none", "icp", "poses"], Matrix4] = "none",
    icp_metric: Literal["point-to-plane", "point-to-point"] = "point-to-plane",
    icp_voxel: float = 0.0,
    icp_search: float = 4.0,
    protocol: Literal["interpolate", "chunks", "chunks-all", "patches"] = "interpolate",
    num_points: int = 2048,
    sampling: Literal["fps", "random"] = "fps",
    batch_size: int = 8,
    seed: int = 0,
    max_range: float = 0.0,
    fov: float = 360.0,
    gate_threshold: float = 0.0,
    network_scope: Literal["everywhere", "unexplained"] = "everywhere",
    passes: int = 1,
    features: Literal["none", "color"] = "none",
    device: str = "cpu",
    refine: Literal["none", "clusters", "tto", "tto+clusters", "rigid", "rigid+clusters"] = "none",
    deskew_flow: bool = False,
    sweep_rate: float = 10.0,
    tto_steps: int = 20,
    tto_lr: float = 0.0001,
    tto_batch: int = 4,
    rigid_surface_distance: float = 0.2,
    rigid_flow_distance: float = 1.0,
    cluster_search: float = 2.0,
    cluster_radius: float = 1.25,
    cluster_min_points: int = 10,
    cluster_max_points: int = 0,
    cluster_icp_ratio: float = 0.6,
    cluster_min_motion: float = 0.0,
    cluster_max_extent: float = 0.0,
    cluster_split_depth: int = 0,
    cluster_static_score: float = 0.0,
    cluster_nonrigid_extent: float = 0.0,
    cluster_nonrigid_distance: float = 0.3,
    cluster_nonrigid_smoothing: float = 0.25,
    cluster_min_constraint: float = 0.0,
    cluster_icp_metric: Literal["point-to-point", "point-to-plane"] = "point-to-point",
) -> FlowEstimate:
    """The scene flow of every point of pc1 towards pc2, as `sceneflow infer` computes it. ego_motion="poses" takes
    the Pair's own ego motion; a 4x4 matrix gives it directly. The options are infer's flags with '_' for '-'."""

def flow_metrics(flow: Points, truth: Points, mask: Optional[npt.ArrayLike] = None) -> dict[str, float]:
    """EPE3D (m), ACC05, ACC10, Outliers (shares) and points, over mask (every point by default)."""

def three_way_epe(pair: Pair, flow: Points, scored: Optional[npt.ArrayLike] = None) -> Optional[dict[str, Any]]:
    """The 2023 Argoverse 2 challenge's three-way EPE of a labelled pair; None without ground truth or foreground
    labels. scored defaults to the non-ground points with a known ground truth."""

def bucketed_epe(pair: Pair, flow: Points, scored: Optional[npt.ArrayLike] = None) -> Optional[dict[str, Any]]:
    """The 2024 Argoverse 2 challenge's bucketed normalized EPE per meta-class, with mean_dynamic; None without
    ground truth, classes or an ego motion."""
