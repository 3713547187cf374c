"""Metrics against test-only, loop-based re-implementations of the official tools' algorithms.

`devkit_reference` follows `evaluate_odometry.cpp` of the KITTI devkit step by step, in its float32
arithmetic (distances, trace, error sums); the TUM references follow `associate.py`,
`evaluate_ate.py` (with the Sim(3) scale of the monocular variant) and `evaluate_rpe.py
--fixed_delta`. The values they give on the real files are recorded in `RECORDED`. evo, where installed,
is a second oracle of the alignment, ATE and RPE errors.
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest
import torch
from torchmetrics.utilities import dim_zero_cat

from dvo import geometry
from dvo.core.align import degeneracy, umeyama
from dvo.evaluation import evaluate_kitti, evaluate_tum
from dvo.metrics import (
    AbsoluteTrajectoryError,
    FlowEPE,
    KittiDrift,
    RelativePoseError,
    ate_errors,
    rmse,
    rpe_errors,
    segment_errors,
    summarise,
)
from dvo.trajectory import Trajectory, associate, read_kitti, read_tum
from tests.reference import take_greedily

REL = 2e-4  # agreement demanded with the official tools
f32 = np.float32

# (t_rel %, r_rel deg/100 m, segments) of the devkit reference; (ATE m, RPE m/s, RPE deg, pairs[, scale]) of TUM.
RECORDED = {
    "KITTI_00_ORB.txt": (0.6997337, 0.2533521, 3283),
    "KITTI_00_SPTAM.txt": (1.4869655, 0.5577286, 3283),
    "fr2_desk_ORB.txt": (0.00814397, 0.00716111, 0.45500542, 1998),
    "fr2_desk_ORB_kf_mono.txt": (0.00789978, 0.00732492, 0.44369089, 107, 2.2283438),
}


# ----------------------------------------------------------------------------- references
def devkit_reference(gt: np.ndarray, est: np.ndarray) -> tuple[float, float, list[tuple[float, float, float]]]:
    """KITTI devkit: t_rel %, r_rel deg/100 m and [(length, t_err, r_err)] per segment, float32 as in C++."""
    dist = [f32(0)]
    for i in range(1, len(gt)):
        dx, dy, dz = (f32(gt[i - 1, k, 3] - gt[i, k, 3]) for k in range(3))
        dist.append(f32(dist[-1] + np.sqrt(dx * dx + dy * dy + dz * dz)))
    segments = []
    for first in range(0, len(gt), 10):
        for length in (100, 200, 300, 400, 500, 600, 700, 800):
            limit = f32(dist[first] + f32(length))
            last = next((i for i in range(first, len(gt)) if dist[i] > limit), -1)
            if last == -1:
                continue
            delta_gt = np.linalg.inv(gt[first]) @ gt[last]
            delta_est = np.linalg.inv(est[first]) @ est[last]
            E = np.linalg.inv(delta_est) @ delta_gt
            d = f32(0.5 * (float(f32(f32(E[0, 0]) + f32(E[1, 1])) + f32(E[2, 2])) - 1.0))
            r_err = f32(np.arccos(max(min(d, f32(1)), f32(-1))))
            tx, ty, tz = f32(E[0, 3]), f32(E[1, 3]), f32(E[2, 3])
            t_err = f32(np.sqrt(tx * tx + ty * ty + tz * tz))
            segments.append((length, f32(t_err / f32(length)), f32(r_err / f32(length))))
    t_sum, r_sum = f32(0), f32(0)
    for _, t, r in segments:
        t_sum, r_sum = f32(t_sum + t), f32(r_sum + r)
    n = f32(len(segments))
    return float(t_sum / n) * 100, float(r_sum / n) * 180 / math.pi * 100, segments


def read_file_list(path) -> dict[float, list[float]]:
    """`associate.read_file_list`: a dict stamp -> values (a repeated stamp keeps the later line)."""
    lines = path.read_text().replace(",", " ").replace("\t", " ").split("\n")
    rows = [[v for v in line.split(" ") if v.strip()] for line in lines if line and line[0] != "#"]
    return {float(r[0]): [float(v) for v in r[1:]] for r in rows if len(r) > 1}


def associate_reference(first: dict, second: dict, max_dt: float = 0.02) -> list[tuple[float, float]]:
    """`associate.associate`: candidate pairs sorted by (|dt|, a, b), accepted greedily.

    The official tool forms all pairs; only pairs within 0.1 s are formed here to keep the test fast
    (pairs farther apart are rejected by the tool anyway).
    """
    b_sorted = np.array(sorted(second))
    candidates = []
    for a in sorted(first):
        for b in b_sorted[np.searchsorted(b_sorted, a - 0.1) : np.searchsorted(b_sorted, a + 0.1)]:
            if abs(a - b) < max_dt:
                candidates.append((abs(a - b), a, float(b)))
    return take_greedily(candidates, first, second)


def ate_reference(model: np.ndarray, data: np.ndarray, with_scale: bool) -> tuple[float, float]:
    """`evaluate_ate.align` on 3xN matrices (Horn via SVD), with the monocular variant's scale."""
    mz, dz = model - model.mean(1, keepdims=True), data - data.mean(1, keepdims=True)
    W = sum(np.outer(mz[:, c], dz[:, c]) for c in range(model.shape[1]))
    U, _, Vh = np.linalg.svd(W.T)
    S = np.eye(3)
    if np.linalg.det(U) * np.linalg.det(Vh) < 0:
        S[2, 2] = -1
    rot = U @ S @ Vh
    s = 1.0
    if with_scale:
        rotated = rot @ mz
        s = sum(dz[:, c] @ rotated[:, c] for c in range(mz.shape[1])) / sum(
            mz[:, c] @ mz[:, c] for c in range(mz.shape[1])
        )
    trans = data.mean(1, keepdims=True) - s * rot @ model.mean(1, keepdims=True)
    error = np.sqrt(((s * rot @ model + trans - data) ** 2).sum(0))
    return float(np.sqrt(error @ error / len(error))), s


def transform44(row: list[float]) -> np.ndarray:
    """`evaluate_rpe.transform44`: pose of `tx ty tz qx qy qz qw` (quaternion normalised)."""
    q = np.array(row[3:7], dtype=np.float64)
    q *= np.sqrt(2.0 / (q @ q))
    q = np.outer(q, q)
    return np.array(
        [
            [1.0 - q[1, 1] - q[2, 2], q[0, 1] - q[2, 3], q[0, 2] + q[1, 3], row[0]],
            [q[0, 1] + q[2, 3], 1.0 - q[0, 0] - q[2, 2], q[1, 2] - q[0, 3], row[1]],
            [q[0, 2] - q[1, 3], q[1, 2] + q[0, 3], 1.0 - q[0, 0] - q[1, 1], row[2]],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def find_closest_index(L: list[float], t: float) -> int:
    """`evaluate_rpe.find_closest_index`: binary search remembering the closest stamp visited."""
    beginning, end, best, difference = 0, len(L), 0, abs(L[0] - t)
    while beginning < end:
        middle = (end + beginning) // 2
        if abs(L[middle] - t) < difference:
            difference, best = abs(L[middle] - t), middle
        if t == L[middle]:
            return middle
        if L[middle] > t:
            end = middle
        else:
            beginning = middle + 1
    return best


def rpe_reference(gt: dict, est: dict, delta: float = 1.0, scale: float = 1.0) -> tuple[float, float, int]:
    """`evaluate_rpe.evaluate_trajectory` with `--fixed_delta --delta_unit s`, all pairs kept."""
    gt_poses = {k: transform44(v) for k, v in gt.items()}
    est_poses = {k: transform44(v) for k, v in est.items()}
    stamps_gt, stamps_est = sorted(gt_poses), sorted(est_poses)
    pairs = [(i, find_closest_index(stamps_est, stamps_est[i] + delta)) for i in range(len(stamps_est))]
    pairs = [(i, j) for i, j in pairs if j != len(stamps_est) - 1]
    max_gap = 2 * np.median([s - t for s, t in zip(stamps_gt[1:], stamps_gt[:-1], strict=True)])
    trans, rot = [], []
    for i, j in pairs:
        s0, s1 = stamps_est[i], stamps_est[j]
        g0, g1 = stamps_gt[find_closest_index(stamps_gt, s0)], stamps_gt[find_closest_index(stamps_gt, s1)]
        if abs(g0 - s0) > max_gap or abs(g1 - s1) > max_gap:
            continue
        back = np.linalg.inv(est_poses[s1]) @ est_poses[s0]
        back[:3, 3] *= scale
        E = np.linalg.inv(back) @ (np.linalg.inv(gt_poses[g1]) @ gt_poses[g0])
        trans.append(np.linalg.norm(E[:3, 3]))
        rot.append(np.arccos(min(1, max(-1, (np.trace(E[:3, :3]) - 1) / 2))))
    t, r = np.array(trans), np.array(rot)
    return float(np.sqrt(t @ t / len(t))), float(np.sqrt(r @ r / len(r)) * 180 / np.pi), len(t)


# ----------------------------------------------------------------------------- fixtures
@pytest.fixture(scope="module")
def kitti(shared_data):
    folder = shared_data / "trajectories"
    gt = read_kitti(folder / "kitti_gt" / "00.txt").poses
    return gt, {
        name: read_kitti(folder / "estimates" / name).poses for name in ("KITTI_00_ORB.txt", "KITTI_00_SPTAM.txt")
    }


@pytest.fixture(scope="module")
def desk(shared_data):
    folder = shared_data / "trajectories" / "estimates"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the real ground truth repeats one stamp
        gt = read_tum(folder / "fr2_desk_groundtruth.txt")
    names = ("fr2_desk_ORB.txt", "fr2_desk_ORB_kf_mono.txt")
    lists = {name: read_file_list(folder / name) for name in (*names, "fr2_desk_groundtruth.txt")}
    return gt, {name: read_tum(folder / name) for name in names}, lists


# ----------------------------------------------------------------------------- KITTI
@pytest.mark.parametrize("name", ["KITTI_00_ORB.txt", "KITTI_00_SPTAM.txt"])
def test_kitti_drift_equals_devkit(kitti, name):
    gt, estimates = kitti
    t_ref, r_ref, segments = devkit_reference(gt.numpy(), estimates[name].numpy())
    out = summarise(segment_errors(estimates[name], gt))
    assert out["n_segments"] == len(segments) == RECORDED[name][2]
    assert out["t_rel"] == pytest.approx(t_ref, rel=REL)
    assert out["r_rel"] == pytest.approx(r_ref, rel=REL)
    assert (t_ref, r_ref) == pytest.approx(RECORDED[name][:2], rel=1e-6)
    for row in out["per_length"]:
        errors = [(t, r) for length, t, r in segments if length == row["length"]]
        assert row["n_segments"] == len(errors)
        assert row["t_rel"] == pytest.approx(100 * np.mean([t for t, _ in errors]), rel=REL)
        assert row["r_rel"] == pytest.approx(np.degrees(np.mean([r for _, r in errors])) * 100, rel=REL)


def test_kitti_flat_mean_is_not_the_mean_of_length_means(kitti):
    gt, estimates = kitti
    out = summarise(segment_errors(estimates["KITTI_00_ORB.txt"], gt))
    assert out["t_rel"] != pytest.approx(np.mean([row["t_rel"] for row in out["per_length"]]), rel=1e-3)
    assert sum(row["n_segments"] for row in out["per_length"]) == out["n_segments"]


def test_kitti_drift_invariances(kitti):
    gt, estimates = kitti
    est = estimates["KITTI_00_SPTAM.txt"]
    base = summarise(segment_errors(est, gt))
    assert summarise(segment_errors(gt, gt))["t_rel"] == pytest.approx(0, abs=1e-9)
    rigid = geometry.pose_from_vec(torch.tensor([3.0, -1.0, 2.0, 0.1, -0.2, 0.3], dtype=torch.float64))
    moved = summarise(segment_errors(rigid @ est, gt))
    assert (moved["t_rel"], moved["r_rel"]) == pytest.approx((base["t_rel"], base["r_rel"]), rel=1e-5)
    scaled = est.clone()
    scaled[:, :3, 3] *= 1.2
    out = summarise(segment_errors(scaled, gt))
    assert out["r_rel"] == base["r_rel"]
    assert out["t_rel"] != pytest.approx(base["t_rel"], rel=1e-2)


def test_kitti_short_sequence_has_no_segments():
    poses = geometry.pose_from_vec(torch.zeros(50, 6, dtype=torch.float64))
    poses[:, 2, 3] = torch.arange(50.0)  # 49 m, shorter than 100 m
    out = summarise(segment_errors(poses, poses))
    assert out["n_segments"] == 0 and math.isnan(out["t_rel"]) and out["per_length"] == []


# ----------------------------------------------------------------------------- TUM
@pytest.mark.parametrize(("name", "align"), [("fr2_desk_ORB.txt", "se3"), ("fr2_desk_ORB_kf_mono.txt", "sim3")])
def test_tum_ate_and_rpe_equal_the_tum_tools(desk, name, align):
    gt, estimates, lists = desk
    est = estimates[name]
    index_gt, index_est = associate(gt.timestamps, est.timestamps)
    matches = associate_reference(lists["fr2_desk_groundtruth.txt"], lists[name])
    assert [
        (float(gt.timestamps[i]), float(est.timestamps[j])) for i, j in zip(index_gt, index_est, strict=True)
    ] == matches

    errors, alignment = ate_errors(est.positions[index_est], gt.positions[index_gt], align)
    model = np.array([lists[name][b][:3] for _, b in matches]).T
    data = np.array([lists["fr2_desk_groundtruth.txt"][a][:3] for a, _ in matches]).T
    ate_ref, scale_ref = ate_reference(model, data, with_scale=align == "sim3")
    assert rmse(errors) == pytest.approx(ate_ref, rel=REL)
    assert float(alignment.s) == pytest.approx(scale_ref, rel=REL)

    scale = float(alignment.s)
    rpe = rpe_errors(est.timestamps, est.poses, gt.timestamps, gt.poses, scale=scale)
    trans_ref, rot_ref, n_ref = rpe_reference(lists["fr2_desk_groundtruth.txt"], lists[name], scale=scale)
    assert len(rpe.trans) == n_ref
    assert rmse(rpe.trans) == pytest.approx(trans_ref, rel=REL)
    assert math.degrees(rmse(rpe.rot)) == pytest.approx(rot_ref, rel=REL)

    recorded = RECORDED[name]
    assert (ate_ref, trans_ref, rot_ref) == pytest.approx(recorded[:3], rel=1e-6)
    assert n_ref == recorded[3]
    if align == "sim3":
        assert scale_ref == pytest.approx(recorded[4], rel=1e-6)


def test_rpe_pairs_skip_the_last_pose_and_ground_truth_gaps():
    stamps = np.arange(0.0, 10.0, 0.5)
    poses = np.tile(np.eye(4), (len(stamps), 1, 1))
    poses[:, 0, 3] = stamps  # 1 m/s along x
    slow = poses.copy()
    slow[:, 0, 3] *= 0.5
    e = rpe_errors(stamps, slow, stamps, poses)
    i, j = e.pairs.T
    assert (j == i + 2).all() and i.tolist() == list(range(len(stamps) - 3))  # j = last pose: dropped
    np.testing.assert_allclose(e.trans, 0.5, rtol=0, atol=1e-12)
    assert np.abs(rpe_errors(stamps, slow, stamps, poses, scale=2.0).trans).max() < 1e-12
    # Ground truth missing 3.0 .. 7.0 s: estimate stamps 4.0 .. 6.0 s lie more than 2 x 0.5 s from it.
    kept = np.r_[0:6, 15:20]
    gapped = rpe_errors(stamps, slow, stamps[kept], poses[kept])
    assert gapped.pairs[:, 0].tolist() == [0, 1, 2, 3, 4, 5, 13, 14, 15, 16]


# ----------------------------------------------------------------------------- alignment
@pytest.mark.parametrize("mode", ["se3", "sim3", "scale", "none"])
def test_umeyama_recovers_known_transform(mode):
    rng = np.random.default_rng(0)
    src = rng.normal(size=(100, 3))
    R = geometry.so3_exp(torch.tensor([0.3, -1.2, 2.0], dtype=torch.float64)).numpy() if mode in ("se3", "sim3") \
        else np.eye(3)
    s = {"sim3": 2.5, "scale": 0.3}.get(mode, 1.0)
    t = np.array([1.0, -2.0, 0.5]) if mode in ("se3", "sim3") else np.zeros(3)
    dst = s * src @ R.T + t
    fit = umeyama(src, dst, mode)
    np.testing.assert_allclose(fit.apply_points(src), dst, atol=1e-10, rtol=0)
    assert fit.s == pytest.approx(s, abs=1e-10)


def test_umeyama_reflection_case_gives_rotation():
    src = np.random.default_rng(1).normal(size=(50, 3))
    fit = umeyama(src, src * [1.0, 1.0, -1.0], "se3")  # a mirror: the best proper rotation
    assert np.linalg.det(fit.R) > 0


def test_alignment_degeneracies_are_named():
    rng = np.random.default_rng(2)
    moving, still = rng.normal(size=(20, 3)), np.tile([0.1, 0.2, 0.3], (20, 1))
    line = np.outer(np.arange(20.0), [1.0, 2.0, 0.5])
    assert "does not move" in degeneracy(still, moving, "sim3")
    assert "ground truth does not move" in degeneracy(moving, still, "sim3")
    assert "at least 3 positions, got 2" in degeneracy(moving[:2], moving[:2], "se3")
    assert "origin" in degeneracy(np.zeros((20, 3)), moving, "scale")
    assert degeneracy(still, moving, "se3") is None and degeneracy(still, moving, "none") is None
    # On a line the rotation about it is free, but every optimal rotation gives the same errors.
    assert degeneracy(line, moving, "sim3") is None
    errors, _ = ate_errors(line, moving, "sim3")
    spun = line @ geometry.so3_exp(torch.tensor([1.0, 2.0, 0.5], dtype=torch.float64) / 2.3).numpy().T
    np.testing.assert_allclose(ate_errors(spun, moving, "sim3")[0], errors, atol=1e-9)


# ----------------------------------------------------------------------------- evo as an oracle
def evo_ate(est: np.ndarray, gt: np.ndarray, with_scale: bool) -> float:
    """evo's APE (translation part, RMSE) of associated (N, 4, 4) poses after its Umeyama alignment."""
    from evo.core import metrics, trajectory

    ref, moving = trajectory.PosePath3D(poses_se3=list(gt)), trajectory.PosePath3D(poses_se3=list(est))
    moving.align(ref, correct_scale=with_scale)
    ape = metrics.APE(metrics.PoseRelation.translation_part)
    ape.process_data((ref, moving))
    return ape.get_statistic(metrics.StatisticsType.rmse)


def evo_rpe(est: np.ndarray, gt: np.ndarray, pairs: np.ndarray, gt_pairs: np.ndarray) -> tuple[float, float]:
    """evo's RPE formula (translation m, rotation deg, RMSE) on the given pose pairs.

    evo's error is `inv(Q_rel) @ P_rel`, the TUM tool's `P_rel @ inv(Q_rel)`: on the reversed pair (j, i)
    evo's error is the inverse of the tool's, whose translation has the same norm and rotation the same angle.
    """
    from evo.core import lie_algebra, metrics

    E = [metrics.RPE.rpe_base(gt[gj], gt[gi], est[j], est[i]) for (i, j), (gi, gj) in zip(pairs, gt_pairs, strict=True)]
    trans = np.array([np.linalg.norm(e[:3, 3]) for e in E])
    rot = np.array([lie_algebra.so3_log_angle(e[:3, :3], degrees=True) for e in E])
    return float(np.sqrt(np.mean(trans**2))), float(np.sqrt(np.mean(rot**2)))


@pytest.mark.parametrize("align", ["none", "sim3"])
def test_kitti_ate_equals_evo(kitti, align):
    pytest.importorskip("evo", reason="evo is not installed (pip install -e '.[dev]')")
    gt, estimates = kitti
    est = estimates["KITTI_00_ORB.txt"]
    result = evaluate_kitti(Trajectory(gt), Trajectory(est), align)
    assert result["ate"] == pytest.approx(evo_ate(est.numpy(), gt.numpy(), with_scale=align == "sim3"), rel=1e-6)


@pytest.mark.parametrize(("name", "align"), [("fr2_desk_ORB.txt", "se3"), ("fr2_desk_ORB_kf_mono.txt", "sim3")])
def test_tum_ate_and_rpe_equal_evo(desk, name, align):
    """On the pairs dvo associates and selects (those equal the TUM tools', above), alignment, ATE and the
    RPE errors equal evo's."""
    pytest.importorskip("evo", reason="evo is not installed (pip install -e '.[dev]')")
    gt, estimates, _ = desk
    est = estimates[name]
    result = evaluate_tum(gt, est, align)
    index_gt, index_est = associate(gt.timestamps, est.timestamps)
    P, Q = est.poses.numpy(), gt.poses.numpy()
    assert result["ate"] == pytest.approx(evo_ate(P[index_est], Q[index_gt], with_scale=align == "sim3"), rel=1e-6)
    scale = result.get("scale", 1.0)
    rpe = rpe_errors(est.timestamps, est.poses, gt.timestamps, gt.poses, scale=scale)
    scaled = P.copy()
    scaled[:, :3, 3] *= scale
    trans, rot = evo_rpe(scaled, Q, rpe.pairs, rpe.gt_pairs)
    assert (result["rpe_trans"], result["rpe_rot"]) == pytest.approx((trans, rot), rel=1e-6)
    assert result["n_pairs"] == len(rpe.pairs) == RECORDED[name][3]


# ----------------------------------------------------------------------------- DDP
def gather_into(metrics: list) -> None:
    """Emulate torchmetrics' DDP sync on `metrics[0]`, each metric playing one rank.

    Each rank's list states are pre-concatenated (an empty rank sends the empty float64 tensor
    torchmetrics makes for it) and the fake all_gather returns them in rank order.
    """
    first = metrics[0]

    def local(metric, attr):
        state = getattr(metric, attr)
        return dim_zero_cat(state) if state else torch.tensor([], dtype=metric.dtype)

    gathered = iter([[local(m, attr) for m in metrics] for attr in first._reductions])
    first._sync_dist(dist_sync_fn=lambda tensor, group=None: next(gathered))


def kitti_metric(kitti, names):
    gt, estimates = kitti
    metric = KittiDrift()
    for name in names:
        metric.update(estimates[name], gt, sequence=name)
    return metric


def test_kitti_metric_pools_and_reports_sequences(kitti):
    out = kitti_metric(kitti, ["KITTI_00_ORB.txt", "KITTI_00_SPTAM.txt"]).compute()
    orb, sptam = (out["per_sequence"][n] for n in ("KITTI_00_ORB.txt", "KITTI_00_SPTAM.txt"))
    assert orb["t_rel"] == pytest.approx(RECORDED["KITTI_00_ORB.txt"][0], rel=REL)
    assert out["n_segments"] == orb["n_segments"] + sptam["n_segments"]
    assert out["average"]["t_rel"] == pytest.approx((orb["t_rel"] + sptam["t_rel"]) / 2)
    pooled = (orb["r_rel"] * orb["n_segments"] + sptam["r_rel"] * sptam["n_segments"]) / out["n_segments"]
    assert out["r_rel"] == pytest.approx(pooled)


@pytest.mark.parametrize("merge", ["merge_state", "gather"])
def test_kitti_metric_merges_ranks(kitti, merge):
    full = kitti_metric(kitti, ["KITTI_00_ORB.txt", "KITTI_00_SPTAM.txt"]).compute()
    ranks = [kitti_metric(kitti, ["KITTI_00_ORB.txt"]), kitti_metric(kitti, ["KITTI_00_SPTAM.txt"]), KittiDrift()]
    if merge == "merge_state":
        for other in ranks[1:]:
            ranks[0].merge_state(other)
    else:
        gather_into(ranks)
    out = ranks[0].compute()
    assert out["t_rel"] == pytest.approx(full["t_rel"], rel=1e-12)
    assert out["per_sequence"].keys() == full["per_sequence"].keys()
    assert out["average"] == pytest.approx(full["average"], rel=1e-12)


@pytest.mark.filterwarnings("ignore:The ``compute`` method")
def test_metrics_of_ranks_without_data():
    empty = [KittiDrift(), KittiDrift()]
    gather_into(empty)
    out = empty[0].compute()
    assert out["n_segments"] == 0 and out["per_sequence"] == {} and math.isnan(out["average"]["t_rel"])
    rpe = [RelativePoseError(), RelativePoseError()]
    gather_into(rpe)
    assert rpe[0].compute()["n_pairs"] == 0
    assert math.isnan(AbsoluteTrajectoryError().compute()["ate"])


def test_tum_metrics_merge_ranks(desk):
    gt, estimates, _ = desk
    est = estimates["fr2_desk_ORB.txt"]
    index_gt, index_est = associate(gt.timestamps, est.timestamps)
    halves = [slice(0, 1200), slice(1200, None)]
    ate = [AbsoluteTrajectoryError("se3") for _ in range(3)]
    rpe = [RelativePoseError() for _ in range(3)]
    for k, part in enumerate(halves):
        ate[k].update(est.positions[index_est][part], gt.positions[index_gt][part], sequence=f"part{k}")
        rpe[k].update(est.timestamps[part], est.poses[part], gt.timestamps, gt.poses, sequence=f"part{k}")
    gather_into(ate)
    gather_into(rpe)
    a, r = ate[0].compute(), rpe[0].compute()
    assert a["n_positions"] == len(index_gt)
    parts = [a["per_sequence"][f"part{k}"] for k in range(2)]
    pooled = math.sqrt(sum(p["ate"] ** 2 * p["n_positions"] for p in parts) / a["n_positions"])
    assert a["ate"] == pytest.approx(pooled, rel=1e-12)
    assert r["n_pairs"] == sum(r["per_sequence"][f"part{k}"]["n_pairs"] for k in range(2))
    assert r["average"]["rpe_trans"] == pytest.approx(
        sum(r["per_sequence"][f"part{k}"]["rpe_trans"] for k in range(2)) / 2
    )


def test_ate_accepts_poses_and_reports_scale():
    g = torch.Generator().manual_seed(3)
    gt = geometry.pose_from_vec(torch.randn(40, 6, generator=g, dtype=torch.float64))
    est = gt.clone()
    est[:, :3, 3] = 0.5 * est[:, :3, 3] @ geometry.so3_exp(torch.tensor([0.1, 0.2, 0.3], dtype=torch.float64)).T + 1
    metric = AbsoluteTrajectoryError("sim3")
    metric.update(est, gt, sequence="a")
    out = metric.compute()
    assert out["ate"] < 1e-9 and out["per_sequence"]["a"]["scale"] == pytest.approx(2.0)
    rigid_only = AbsoluteTrajectoryError("se3")
    rigid_only.update(est, gt, sequence="a")
    assert rigid_only.compute()["ate"] > 0.1 and "scale" not in rigid_only.compute()


# ----------------------------------------------------------------------------- flow
@pytest.mark.filterwarnings("ignore:The ``compute`` method")
def test_flow_epe_over_valid_pixels_and_ranks():
    flow = torch.zeros(2, 2, 3, 4)
    target = torch.zeros(2, 2, 3, 4)
    target[0, 0] = 3.0
    target[0, 1] = 4.0  # EPE 5 on sample 0, 0 on sample 1
    valid = torch.ones(2, 3, 4, dtype=torch.bool)
    valid[1, :, :2] = False
    metric, other = FlowEPE(), FlowEPE()
    metric.update(flow, target, valid)
    other.update(flow[1:], target[1:])
    assert float(metric.compute()) == pytest.approx(5 * 12 / 18)
    merged = FlowEPE()
    for rank in (metric, other):
        merged.merge_state(rank)
    assert float(merged.compute()) == pytest.approx(5 * 12 / 30)
    assert math.isnan(float(FlowEPE().compute()))
