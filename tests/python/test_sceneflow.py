"""The Python module against the CLI and against independent references (run by CTest: python.pytest).

Environment: PYTHONPATH holds the built package; SCENEFLOW_CLI is the built tool; SCENEFLOW_SOURCE_DIR the source
tree (models, test fixtures); SCENEFLOW_REALDATA (optional) the real sweeps."""

import json
import os
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

import sceneflow

CLI = os.environ["SCENEFLOW_CLI"]
SOURCE = os.environ["SCENEFLOW_SOURCE_DIR"]
REALDATA = os.environ.get("SCENEFLOW_REALDATA", os.path.join(SOURCE, "..", "shared", "realdata"))

PIPELINE = {"ground": "ransac", "ego_motion": "icp", "icp_voxel": 0.3, "refine": "clusters", "cluster_max_points": 1000}


def cli(*args):
    run = subprocess.run([CLI, "--quiet", *args], capture_output=True, text=True)
    assert run.returncode == 0, run.stdout + run.stderr
    return run.stdout


def flags(options):
    out = []
    for key, value in options.items():
        out += ["--" + key.replace("_", "-"), str(value)]
    return out


@pytest.fixture(scope="session")
def pair_file(tmp_path_factory):
    """A simulated 360° pair of about 120k points a sweep (labelled, with poses), written by the CLI: the sweeps of
    benchmarks/refine_bench.cpp and benchmarks/python_bench.py."""
    out = tmp_path_factory.mktemp("sim") / "kitti"
    config = out.parent / "sim.json"
    config.write_text(json.dumps({"crop_fov_deg": 360, "sensor": {"azimuth_step_deg": 360.0 / 1875.0}}))
    cli("simulate", "--preset", "kitti-like", "--config", str(config), "--train", "0", "--test", "1", "--seed", "3",
        "--out", str(out))
    files = sorted((out / "test").glob("*.npz"))
    assert files, "simulate wrote no pair"
    return str(files[0])


def test_version_is_the_tools():
    assert sceneflow.__version__ == cli("--version").split()[-1]


def test_estimate_flow_gives_the_clis_flow(pair_file, tmp_path):
    for options in (PIPELINE, {"ground": "labels", "ego_motion": "poses", "refine": "clusters"},
                    {"ground": "ransac", "ego_motion": "icp", "refine": "none"}):
        out = tmp_path / "flow.npy"
        cli("infer", pair_file, *flags(options), "-o", str(out))
        expected = np.load(out)
        pair = sceneflow.read_pair(pair_file)
        assert len(pair.pos1) > 100000
        got = sceneflow.estimate_flow(pair, **options).flow
        assert got.shape == expected.shape
        assert np.abs(got - expected).max() <= 1e-6, options


def test_estimate_flow_with_a_model_gives_the_clis_flow(pair_file, tmp_path):
    model = os.path.join(SOURCE, "models", "flownet3d-kitti-residual-label-free.pt")
    options = {"ground": "labels", "ego_motion": "icp", "icp_voxel": 0.3, "protocol": "patches", "num_points": 1024,
               "gate_threshold": 0.5}
    out = tmp_path / "flow.npy"
    cli("infer", "-m", model, pair_file, *flags(options), "-o", str(out))
    got = sceneflow.estimate_flow(sceneflow.read_pair(pair_file), model=sceneflow.Model(model), **options).flow
    assert np.abs(got - np.load(out)).max() <= 1e-6
    # The network only where the ego motion leaves a cluster unexplained: the CLI's flow, and fewer network points.
    options.update({"refine": "clusters", "cluster_max_points": 1000, "cluster_static_score": 0.08,
                    "network_scope": "unexplained"})
    cli("infer", "-m", model, pair_file, *flags(options), "-o", str(out))
    scoped = sceneflow.estimate_flow(sceneflow.read_pair(pair_file), model=sceneflow.Model(model), **options)
    assert np.abs(scoped.flow - np.load(out)).max() <= 1e-6
    assert 0 < scoped.from_network.sum() < 0.5 * len(scoped.flow)
    with pytest.raises(sceneflow.ConfigError, match="network_scope"):
        sceneflow.estimate_flow(sceneflow.read_pair(pair_file), model=sceneflow.Model(model),
                                **dict(options, cluster_static_score=0.0))


def test_arrays_and_an_explicit_ego_motion(pair_file):
    pair = sceneflow.read_pair(pair_file)
    via_pair = sceneflow.estimate_flow(pair, ground="labels", ego_motion="poses").flow
    # The same from plain float64 arrays with extra columns and the 4x4 motion given directly: the rigid flow T·p − p.
    pc1 = np.hstack([pair.pos1.astype(np.float64), np.ones((len(pair.pos1), 2))])
    est = sceneflow.estimate_flow(pc1, pair.pos2, ego_motion=pair.ego_motion)
    homogeneous = np.hstack([pair.pos1.astype(np.float64), np.ones((len(pair.pos1), 1))])
    rigid = (homogeneous @ pair.ego_motion.T)[:, :3] - pair.pos1
    assert np.abs(est.flow - rigid).max() < 1e-4
    non_ground = pair.labels["ground"] == 0
    assert np.abs(via_pair[non_ground] - rigid[non_ground]).max() < 1e-4
    np.testing.assert_allclose(est.ego_motion, pair.ego_motion)


def test_ego_motion_ground_and_odometry_recover_a_known_motion():
    rng = np.random.default_rng(0)
    ground = np.column_stack([rng.uniform(-30, 30, 6000), rng.uniform(-30, 30, 6000), np.full(6000, -1.7)])
    walls = np.column_stack([rng.uniform(-30, 30, 4000), np.repeat([-8.0, 8.0], 2000), rng.uniform(-1.7, 2.0, 4000)])
    poles = np.column_stack([np.repeat(rng.uniform(-25, 25, 20), 60), np.repeat(rng.uniform(-6, 6, 20), 60),
                             np.tile(np.linspace(-1.7, 3.0, 60), 20)])
    ends = np.column_stack([np.repeat([-30.0, 30.0], 2000), rng.uniform(-8, 8, 4000), rng.uniform(-1.7, 2.0, 4000)])
    world = np.vstack([ground, walls, poles, ends])
    motion = np.eye(4)
    c, s = np.cos(0.02), np.sin(0.02)
    motion[:3, :3] = [[c, -s, 0], [s, c, 0], [0, 0, 1]]
    motion[:3, 3] = [-0.8, 0.1, 0.0]
    moved = (np.hstack([world, np.ones((len(world), 1))]) @ motion.T)[:, :3]
    mask = sceneflow.ground_mask(world, method="ransac")
    assert mask.dtype == np.bool_ and mask[:6000].mean() > 0.99 and mask[6000:].mean() < 0.05, mask.mean()
    estimate, fit = sceneflow.estimate_ego_motion(world, moved)
    assert np.abs(estimate - motion).max() < 1e-3
    assert fit["poor"] is False and fit["inlier_share"] > 0.9, fit
    odometry = sceneflow.Odometry()
    odometry.register(world)
    pose = odometry.register(moved)  # world-from-sensor of the second sweep: the inverse of the motion
    assert np.abs(pose @ motion - np.eye(4)).max() < 1e-2


def test_metrics_against_numpy():
    rng = np.random.default_rng(1)
    truth = rng.normal(size=(500, 3)).astype(np.float32)
    flow = truth + rng.normal(scale=0.05, size=(500, 3)).astype(np.float32)
    m = sceneflow.flow_metrics(flow, truth)
    err = np.linalg.norm(flow - truth, axis=1)
    rel = err / (np.linalg.norm(truth, axis=1) + 1e-10)
    assert m["points"] == 500
    assert m["EPE3D"] == pytest.approx(err.mean(), rel=1e-5)
    assert m["ACC05"] == pytest.approx(np.mean((err < 0.05) | (rel < 0.05)))
    assert m["ACC10"] == pytest.approx(np.mean((err < 0.1) | (rel < 0.1)))
    assert m["Outliers"] == pytest.approx(np.mean((err > 0.3) | (rel > 0.1)))
    half = np.arange(500) < 250
    assert sceneflow.flow_metrics(flow, truth, mask=half)["EPE3D"] == pytest.approx(err[half].mean(), rel=1e-5)


def test_challenge_metrics_of_zero_and_perfect_flow():
    log = sceneflow.open_log(os.path.join(SOURCE, "tests", "io", "data", "av2-log"))
    pair = log[0]
    homogeneous = np.hstack([pair.pos1, np.ones((len(pair.pos1), 1))])
    ego_flow = (homogeneous @ pair.ego_motion.T)[:, :3] - pair.pos1
    perfect = sceneflow.bucketed_epe(pair, pair.flow)
    static_world = sceneflow.bucketed_epe(pair, ego_flow)
    assert perfect["mean_dynamic"] == pytest.approx(0.0, abs=1e-6)
    assert static_world["mean_dynamic"] == pytest.approx(1.0, abs=1e-6)  # no motion of its own recovered
    assert sceneflow.three_way_epe(pair, pair.flow)["full"]["epe_3way"] == pytest.approx(0.0, abs=1e-6)
    no_truth = sceneflow.Pair(pair.pos1, pair.pos2)
    assert sceneflow.three_way_epe(no_truth, ego_flow) is None


@pytest.mark.skipif(not os.path.isdir(os.path.join(REALDATA, "av2-val-pair")), reason="no ../shared/realdata")
def test_challenge_metrics_equal_evals_on_the_real_pair():
    path = os.path.join(REALDATA, "av2-val-pair")
    pair = sceneflow.read_pair(os.path.join(path, "pair.npz"))
    est = pair.estimates["est_flow"]
    scored = (pair.labels["ground"] == 0) & ~np.isnan(est).any(axis=1)
    if "valid" in pair.labels:
        scored &= pair.labels["valid"] != 0
    bucketed = sceneflow.bucketed_epe(pair, np.nan_to_num(est), scored=scored)
    printed = cli("eval", path, "--ground", "labels", "--baseline", "stored").splitlines()
    header = next(i for i, l in enumerate(printed) if "mean dyn |" in l)
    row = printed[header + 1].split("|")[0].split()
    assert bucketed["mean_dynamic"] == pytest.approx(float(row[-1]), abs=1e-4), printed[header + 1]


def test_bad_inputs_raise_one_line_errors(tmp_path):
    good = np.zeros((10, 3), np.float32)
    with pytest.raises(TypeError, match="pc1: dtype int64 is not float32 or float64"):
        sceneflow.estimate_flow(np.zeros((10, 3), np.int64), good, ego_motion="icp")
    with pytest.raises(ValueError, match=r"pc2: shape \(10, 2\) is not"):
        sceneflow.estimate_flow(good, np.zeros((10, 2), np.float32), ego_motion="icp")
    bad = good.copy()
    bad[3, 1] = np.nan
    with pytest.raises(ValueError, match="pc1: row 3 has a non-finite coordinate"):
        sceneflow.estimate_flow(bad, good, ego_motion="icp")
    with pytest.raises(ValueError, match="pc1: the cloud is empty"):
        sceneflow.estimate_flow(np.zeros((0, 3), np.float32), good, ego_motion="icp")
    with pytest.raises(TypeError, match="pc1: expected a NumPy array"):
        sceneflow.estimate_flow([[0, 0, 0]], good, ego_motion="icp")
    with pytest.raises(TypeError, match="unknown option 'cluster_radious'"):
        sceneflow.estimate_flow(good, good, ego_motion="icp", cluster_radious=1.0)
    with pytest.raises(sceneflow.ConfigError, match="ground"):
        sceneflow.estimate_flow(good, good, ego_motion="icp", ground="plane")
    with pytest.raises(sceneflow.ConfigError, match="model"):
        sceneflow.estimate_flow(good, good)  # no model and no ego motion
    with pytest.raises(ValueError, match="ego_motion: expected a 4x4 matrix"):
        sceneflow.estimate_flow(good, good, ego_motion=np.eye(3))
    with pytest.raises(ValueError, match="'poses' needs"):
        sceneflow.estimate_flow(good, good, ego_motion="poses")
    missing = str(tmp_path / "nothing.bin")
    with pytest.raises(sceneflow.FileError, match="nothing.bin"):
        sceneflow.read_cloud(missing)
    corrupt = tmp_path / "corrupt.npz"
    corrupt.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(sceneflow.FileError, match="corrupt.npz"):
        sceneflow.read_pair(str(corrupt))
    with pytest.raises(sceneflow.FileError, match="no_log"):
        sceneflow.open_log(str(tmp_path / "no_log"), format="sweeps")
    with pytest.raises(IndexError):
        sceneflow.open_log(os.path.join(SOURCE, "tests", "io", "data", "av2-log"))[5]
    assert issubclass(sceneflow.FileError, sceneflow.Error) and issubclass(sceneflow.Error, RuntimeError)


def test_the_gil_is_released_while_the_library_computes(pair_file):
    pair = sceneflow.read_pair(pair_file)
    serial = sceneflow.estimate_flow(pair, **PIPELINE).flow.copy()
    done = threading.Event()
    results = []

    def work():
        results.append(sceneflow.estimate_flow(pair, **PIPELINE).flow.copy())
        done.set()

    worker = threading.Thread(target=work)
    worker.start()
    spins = 0
    started = time.perf_counter()
    while not done.is_set():  # Python code running beside the computation: impossible while it holds the GIL
        spins += 1
    worker.join()
    assert spins > 1000, f"only {spins} iterations ran beside the {time.perf_counter() - started:.2f} s computation"
    # Two computations side by side give the serial result.
    threads = [threading.Thread(target=work) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(results) == 3 and all(np.array_equal(r, serial) for r in results)


def test_every_reader_round_trips(tmp_path):
    rng = np.random.default_rng(2)
    xyz = rng.uniform(-20, 20, size=(200, 3)).astype(np.float32)
    intensity = rng.uniform(0, 1, 200).astype(np.float32)
    for name in ("a.bin", "a.pcd.bin", "a.ply", "a.pcd", "a.npy"):
        path = str(tmp_path / name)
        sceneflow.write_cloud(path, xyz, {"intensity": intensity})
        cloud = sceneflow.read_cloud(path)
        assert len(cloud) == 200
        np.testing.assert_array_equal(cloud.xyz, xyz, err_msg=name)
        if name != "a.npy":
            np.testing.assert_allclose(cloud.fields["intensity"], intensity, atol=1e-6, err_msg=name)
    assert not cloud.xyz.flags.writeable
    # Pair files.
    flow = rng.normal(size=(200, 3)).astype(np.float32)
    motion = np.eye(4)
    motion[0, 3] = -1.0
    pair = sceneflow.Pair(xyz, xyz + flow, flow=flow, ego_motion=motion, dt=0.1,
                          labels={"ground": (xyz[:, 2] < -15).astype(np.int32)})
    sceneflow.write_pair(str(tmp_path / "p.npz"), pair)
    back = sceneflow.read_pair(str(tmp_path / "p.npz"))
    np.testing.assert_array_equal(back.pos1, xyz)
    np.testing.assert_array_equal(back.flow, flow)
    np.testing.assert_allclose(back.ego_motion, motion)
    assert back.dt == pytest.approx(0.1)
    np.testing.assert_array_equal(back.labels["ground"], pair.labels["ground"])
    # A folder of sweeps with poses: each pair's ego motion is pose2⁻¹·pose1.
    folder = tmp_path / "sweeps"
    folder.mkdir()
    poses = []
    for k in range(3):
        sceneflow.write_cloud(str(folder / f"{k:06d}.bin"), xyz + k)
        pose = np.eye(4)
        pose[0, 3] = 1.5 * k
        poses.append(pose)
    with open(folder / "poses.txt", "w") as f:
        for p in poses:
            f.write(" ".join(f"{v:.9f}" for v in p[:3].ravel()) + "\n")
    log = sceneflow.open_log(str(folder), format="sweeps")
    assert len(log) == 2 and log.num_sweeps == 3 and log.names == ["000000", "000001", "000002"]
    pairs = list(log)
    assert len(pairs) == 2
    np.testing.assert_array_equal(pairs[1].pos1, xyz + 1)
    np.testing.assert_allclose(pairs[0].ego_motion, np.linalg.inv(poses[1]) @ poses[0], atol=1e-9)
    # A KITTI odometry sequence (poses of the camera, Tr = identity) and a KITTI raw drive (timestamps only).
    seq = tmp_path / "sequences" / "04"
    (seq / "velodyne").mkdir(parents=True)
    (tmp_path / "poses").mkdir()
    for k in range(3):
        sceneflow.write_cloud(str(seq / "velodyne" / f"{k:06d}.bin"), xyz + k)
    with open(tmp_path / "poses" / "04.txt", "w") as f:
        for p in poses:
            f.write(" ".join(f"{v:.9f}" for v in p[:3].ravel()) + "\n")
    (seq / "calib.txt").write_text("P0: 1 0 0 0 0 1 0 0 0 0 1 0\nTr: 1 0 0 0 0 1 0 0 0 0 1 0\n")
    odometry = sceneflow.open_log(str(seq))
    assert odometry.format == "kitti" and len(odometry) == 2
    np.testing.assert_allclose(odometry[1].ego_motion, np.linalg.inv(poses[2]) @ poses[1], atol=1e-6)
    drive = tmp_path / "drive"
    (drive / "velodyne_points" / "data").mkdir(parents=True)
    for k in range(2):
        sceneflow.write_cloud(str(drive / "velodyne_points" / "data" / f"{k:010d}.bin"), xyz)
    (drive / "velodyne_points" / "timestamps.txt").write_text(
        "2011-09-26 13:02:25.000000000\n2011-09-26 13:02:25.103500000\n")
    raw = sceneflow.open_log(str(drive))
    assert raw.format == "kitti" and len(raw) == 1 and raw[0].dt == pytest.approx(0.1035)
    # A nuScenes dataroot of one scene: LIDAR_TOP key frames, the LiDAR 1.8 m above the ego pose.
    root = tmp_path / "nuscenes"
    (root / "samples" / "LIDAR_TOP").mkdir(parents=True)
    (root / "v1.0-mini").mkdir()
    samples, ego, data = [], [], []
    for k in range(2):
        sceneflow.write_cloud(str(root / "samples" / "LIDAR_TOP" / f"k{k}.pcd.bin"), xyz)
        samples.append({"token": f"s{k}", "scene_token": "sc"})
        ego.append({"token": f"e{k}", "timestamp": 1000000 + 50000 * k, "translation": [2.0 * k, 0, 0],
                    "rotation": [1, 0, 0, 0]})
        data.append({"token": f"d{k}", "sample_token": f"s{k}", "ego_pose_token": f"e{k}",
                     "calibrated_sensor_token": "cl", "timestamp": 1000000 + 50000 * k,
                     "filename": f"samples/LIDAR_TOP/k{k}.pcd.bin", "is_key_frame": True})
    tables = {"scene": [{"token": "sc", "name": "scene-0001", "first_sample_token": "s0"}], "sample": samples,
              "sensor": [{"token": "lid", "channel": "LIDAR_TOP", "modality": "lidar"}],
              "calibrated_sensor": [{"token": "cl", "sensor_token": "lid", "translation": [0, 0, 1.8],
                                     "rotation": [1, 0, 0, 0]}], "ego_pose": ego, "sample_data": data}
    for name, table in tables.items():
        (root / "v1.0-mini" / f"{name}.json").write_text(json.dumps(table))
    assert sceneflow.nuscenes_scenes(str(root)) == ["scene-0001"]
    nuscenes = sceneflow.open_log(str(root))
    assert nuscenes.format == "nuscenes" and len(nuscenes) == 1
    np.testing.assert_allclose(nuscenes[0].ego_motion[:3, 3], [-2.0, 0, 0], atol=1e-6)
    assert nuscenes[0].dt == pytest.approx(0.05)
    # The Argoverse 2 log of the io tests: sweeps, poses and the cuboids' flow.
    av2 = sceneflow.open_log(os.path.join(SOURCE, "tests", "io", "data", "av2-log"))
    assert av2.format == "av2" and len(av2) == 1 and av2.has_poses
    first = av2.sweep(0)
    assert len(first) == 6 and first.xyz[3, 0] == np.float32(7.0625)
    np.testing.assert_array_equal(first.fields["intensity"], [1, 2, 3, 4, 5, 6])
    assert av2[0].labels["av2_category"].tolist() == [-1, 18, 18, 18, -1, 16]


def test_the_example_script_runs(pair_file):
    script = os.path.join(SOURCE, "examples", "python", "estimate_flow.py")
    run = subprocess.run([sys.executable, script, pair_file], capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert "EPE3D" in run.stdout


def test_the_stubs_give_infers_defaults():
    """Every keyword of estimate_flow in the type stubs is an `infer` flag with the same default."""
    import ast

    stub = os.path.join(os.path.dirname(sceneflow.__file__), "__init__.pyi")
    tree = ast.parse(open(stub).read())
    fn = next(n for n in tree.body if isinstance(n, ast.FunctionDef) and n.name == "estimate_flow")
    defaults = {a.arg: ast.literal_eval(d) for a, d in zip(fn.args.kwonlyargs, fn.args.kw_defaults)}
    import re

    help_text = cli("infer", "--help")
    assert "--device TEXT" in cli("--help")  # --device is a global option
    for name, default in defaults.items():
        if name == "device":
            continue
        flag = "--" + name.replace("_", "-")
        line = next((l for l in help_text.splitlines() if l.strip().startswith(flag + " ")), None)
        assert line is not None, f"{flag} is not an infer flag"
        if isinstance(default, bool):
            assert "=" not in line.split(flag, 1)[1].split("  ")[0], flag  # a flag, off by default
            continue
        shown = re.search(r"=(\S+)", line)
        assert shown is not None, f"{flag} shows no default"
        shown = shown.group(1)
        if isinstance(default, (int, float)):
            assert float(shown) == pytest.approx(float(default)), (flag, shown, default)
        else:
            assert shown == default, (flag, shown, default)
    assert len(defaults) >= 35
