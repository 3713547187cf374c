"""Classic monocular feature-based visual odometry with OpenCV (the tables' VISO2-M role; `dvo baseline`).

Each consecutive frame pair is tracked on its own: FAST corners with ORB descriptors (or ORB features),
brute-force Hamming matching with Lowe's ratio test, the essential matrix by RANSAC (MAGSAC++,
`cv2.findEssentialMat`) and its decomposition with the cheirality check (`cv2.recoverPose`). A monocular
method has no metric scale: the length of each frame-pair translation is the norm of the ground-truth
relative translation, as monocular VISO2 is evaluated in the papers.

A pair with too little parallax for a translation direction (most RANSAC inliers fail the cheirality
test, as under pure rotation) keeps the rotation of the essential matrix: status `rotation_only`, counted
apart. Its translation is the direction of the last `ok` pair at the pair's ground-truth length (none before
any `ok` pair); a rotation-only pair whose ground-truth step is longer than `MOVING` has an unmeasured
translation and counts towards "lost track" like a lost pair (a hand-held camera turning on the spot does
not, a car on a highway does). The cheirality test keeps points up to `max_depth` baselines away
(OpenCV's default, 50, rejects the distant points of highway footage, whose pairs then all look
rotation-only). A pair whose tracking fails (too few features, matches or
RANSAC inliers, a failed solver) is *lost*: its status says why, and the lost-frame policy replaces its
motion (`constant_velocity`: the last tracked rotation and translation direction, with the pair's
ground-truth length; `identity`: no motion). A sequence with more than `lost_fraction` of its pairs lost
(or rotation-only while moving, below) is marked "lost track" (the X of the paper's tables).

`write_result` writes per sequence `<seq>.txt` (KITTI pose file, or TUM file with the frames' timestamps)
and `<seq>.json` (status summary, per-frame status and metrics); `results_table` tabulates the metrics.
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass
from enum import Enum
from pathlib import Path

import cv2
import numpy as np
import torch
from rich.markup import escape
from rich.table import Table

from dvo.core import poses as core_poses
from dvo.core.stretches import runs
from dvo.data.sequence import Sequence, SequenceReader
from dvo.datasets import DRIFT, profile
from dvo.errors import ConfigError, DataError
from dvo.evaluation import evaluate_kitti, evaluate_tum
from dvo.jsonfile import write_json
from dvo.names import inside
from dvo.trajectory import Trajectory

DETECTORS = ("orb", "fast")
LOST_POLICIES = ("constant_velocity", "identity")
DESCRIPTOR_BYTES = 32  # ORB descriptors are 256 bits
KNN = 2  # neighbours per descriptor for the ratio test
# MAGSAC++ (OpenCV's USAC, a RANSAC with local optimisation): on KITTI 06 with FAST it gives a mean frame-to-frame
# rotation error of 0.045 deg where plain cv2.RANSAC gives 0.14 (ORB: 0.057 and 0.35).
ESSENTIAL_METHOD = cv2.USAC_MAGSAC
TABLE_WIDTH = 140  # characters; the table's 13 columns do not fit the 80 of a pipe
MIN_MOTION = 1e-3  # m, ground-truth steps shorter than this carry no translation direction to compare
MOVING = 0.05  # m per frame: a rotation-only pair whose ground-truth step is longer lost its translation


class Status(str, Enum):
    """Tracking status of a frame: how the motion from the previous frame was obtained."""

    FIRST = "first"  # frame 0, the origin
    OK = "ok"
    FEW_FEATURES = "few_features"  # fewer keypoints than `min_matches` in one of the frames
    FEW_MATCHES = "few_matches"  # fewer ratio-test matches than `min_matches`
    FEW_INLIERS = "few_inliers"  # no essential matrix, or fewer RANSAC inliers than `min_inliers`
    DEGENERATE = "degenerate"  # the five-point solver failed on the matches (degenerate configuration)
    ROTATION_ONLY = "rotation_only"  # too little parallax for a translation direction: rotation kept, no translation


TRACKED = (Status.FIRST, Status.OK, Status.ROTATION_ONLY)  # statuses whose motion is measured, not lost


@dataclass(frozen=True)
class BaselineConfig:
    """Options of the baseline.

    Attributes:
        features: keypoints kept per frame.
        detector: `fast` (FAST corners at full resolution, ORB descriptors) or `orb` (ORB keypoints and
            descriptors; its pyramid-level keypoints are coarser: twice the rotation error on KITTI 06).
        fast_threshold: FAST intensity threshold (grey levels).
        ratio: Lowe's ratio test, best / second-best Hamming distance below this.
        min_matches: fewest matches (and keypoints) to attempt an essential matrix.
        min_inliers: fewest RANSAC inliers, and fewest points passing the cheirality check.
        min_in_front: fraction of the RANSAC inliers that must triangulate in front of both cameras (and
            nearer than `max_depth` baselines); below it the pair has too little parallax for a
            translation direction and only its rotation is measured (`Status.ROTATION_ONLY`).
        max_depth: farthest triangulated point the cheirality test counts, in baselines (`distanceThresh`
            of `cv2.recoverPose`, whose default is 50).
        ransac_threshold: RANSAC inlier threshold, pixels (at the tracked size).
        ransac_confidence: RANSAC confidence.
        lost_policy: `constant_velocity` or `identity`, the motion of a lost frame.
        lost_fraction: a sequence with more than this fraction of lost frames is marked "lost track".
        patch_size: ORB descriptor patch (and border) in pixels; OpenCV's 31 leaves no keypoint in frames
            under about 64 pixels high, so tiny synthetic frames need a smaller one (e.g. 11).
    """

    features: int = 2000
    detector: str = "fast"
    fast_threshold: int = 20
    ratio: float = 0.8
    min_matches: int = 30
    min_inliers: int = 20
    min_in_front: float = 0.5
    max_depth: float = 200.0
    ransac_threshold: float = 1.0
    ransac_confidence: float = 0.999
    lost_policy: str = "constant_velocity"
    lost_fraction: float = 0.2
    patch_size: int = 31

    def __post_init__(self) -> None:
        if self.detector not in DETECTORS:
            raise ConfigError(f"detector must be one of {', '.join(DETECTORS)}, got {self.detector!r}")
        if self.lost_policy not in LOST_POLICIES:
            raise ConfigError(f"lost_policy must be one of {', '.join(LOST_POLICIES)}, got {self.lost_policy!r}")
        if not self.max_depth > 0:
            raise ConfigError(f"max_depth must be > 0 baselines, got {self.max_depth}")
        if not 0.0 <= self.lost_fraction <= 1.0:
            raise ConfigError(f"lost_fraction must lie in [0, 1], got {self.lost_fraction}")
        if not 0.0 <= self.min_in_front <= 1.0:
            raise ConfigError(f"min_in_front must lie in [0, 1], got {self.min_in_front}")
        if self.features < self.min_matches or self.min_inliers < 5:
            raise ConfigError(f"need features >= min_matches and min_inliers >= 5 (five-point algorithm), got "
                              f"features={self.features}, min_matches={self.min_matches}, "
                              f"min_inliers={self.min_inliers}")


@dataclass
class Features:
    """Keypoints of one frame: `points` (M, 2) float32 pixels (x, y) and `descriptors` (M, 32) uint8."""

    points: np.ndarray
    descriptors: np.ndarray


@dataclass
class PairMotion:
    """Motion between two frames as `cv2.recoverPose` gives it: `x_b = R x_a + t` (camera a to camera b).

    Attributes:
        status: `Status.OK` or why tracking failed (then R and t are None).
        R: (3, 3) rotation, or None.
        t: (3,) unit translation direction (zeros for `Status.ROTATION_ONLY`), or None.
        matches: ratio-test matches.
        inliers: RANSAC inliers that pass the cheirality check (RANSAC inliers when that check is not reached).
    """

    status: Status
    R: np.ndarray | None = None
    t: np.ndarray | None = None
    matches: int = 0
    inliers: int = 0


@dataclass
class BaselineResult:
    """Trajectory and tracking record of one sequence (N frames).

    Attributes:
        name, dataset: of the sequence.
        poses: (N, 4, 4) float64 camera-to-world, frame 0 the ground-truth pose of frame 0.
        timestamps: (N,) float64 seconds.
        status: N statuses; frame i tells how the motion from frame i - 1 was obtained.
        steps: (N,) float64 ground-truth length of the step from frame i - 1 (0 for frame 0), metres.
        matches: (N,) int ratio-test matches with the previous frame (0 for frame 0).
        inliers: (N,) int inliers of that pair.
        seconds: tracking time of the whole sequence (decoding included).
        config: the options it ran with (`config.lost_fraction` decides `lost_track`).
    """

    name: str
    dataset: str
    poses: np.ndarray
    timestamps: np.ndarray
    status: list[Status]
    steps: np.ndarray
    matches: np.ndarray
    inliers: np.ndarray
    seconds: float
    config: BaselineConfig

    @property
    def lost(self) -> np.ndarray:
        """(N,) bool, frames whose motion came from the lost-frame policy."""
        return np.array([s not in TRACKED for s in self.status])

    @property
    def n_lost(self) -> int:
        return int(self.lost.sum())

    @property
    def unmeasured(self) -> np.ndarray:
        """(N,) bool, frames whose translation was not measured although the camera moved: lost frames and
        rotation-only pairs with a ground-truth step longer than `MOVING`."""
        rotation_only = np.array([s is Status.ROTATION_ONLY for s in self.status])
        return self.lost | (rotation_only & (self.steps > MOVING))

    @property
    def lost_fraction(self) -> float:
        """Unmeasured frames (see `unmeasured`) over the N - 1 tracked pairs."""
        return int(self.unmeasured.sum()) / max(len(self.status) - 1, 1)

    @property
    def longest_lost(self) -> int:
        """Frames in the longest run of consecutive lost frames."""
        return longest_run(self.lost)

    @property
    def lost_track(self) -> bool:
        return self.lost_fraction > self.config.lost_fraction

    @property
    def seconds_per_frame(self) -> float:
        return self.seconds / len(self.status)

    def summary(self) -> dict:
        """The status summary written to `<seq>.json` (without metrics)."""
        counts = {s.value: self.status.count(s) for s in Status}
        return {
            "sequence": self.name,
            "dataset": self.dataset,
            "frames": len(self.status),
            "n_lost": self.n_lost,
            "lost_fraction": self.lost_fraction,
            "longest_lost": self.longest_lost,
            "lost_track": self.lost_track,
            "n_rotation_only": self.status.count(Status.ROTATION_ONLY),
            "n_unmeasured": int(self.unmeasured.sum()),
            "unmeasured": self.unmeasured.tolist(),
            "seconds_per_frame": self.seconds_per_frame,
            "status_counts": {k: v for k, v in counts.items() if v},
            "status": [s.value for s in self.status],
            "matches": self.matches.tolist(),
            "inliers": self.inliers.tolist(),
            "config": asdict(self.config),
        }


def longest_run(mask: np.ndarray) -> int:
    """Length of the longest run of True in a (N,) bool array."""
    return max((last - first + 1 for first, last in runs(mask)), default=0)


class FeatureExtractor:
    """FAST+ORB or ORB features of grey frames, the OpenCV objects built once for a sequence."""

    def __init__(self, config: BaselineConfig) -> None:
        self.config = config
        # OpenCV's stubs list the factories as `cv2.ORB.create`, not their module-level aliases used here
        self._orb = cv2.ORB_create(nfeatures=config.features, edgeThreshold=config.patch_size,  # type: ignore[attr-defined]
                                   patchSize=config.patch_size)
        self._fast = None
        if config.detector == "fast":
            self._fast = cv2.FastFeatureDetector_create(threshold=config.fast_threshold)  # type: ignore[attr-defined]

    def __call__(self, grey: np.ndarray) -> Features:
        """Features of a (H, W) uint8 frame."""
        if self._fast is None:
            keypoints, descriptors = self._orb.detectAndCompute(grey, None)
        else:
            corners = sorted(self._fast.detect(grey, None), key=lambda k: -k.response)[: self.config.features]
            keypoints, descriptors = self._orb.compute(grey, corners)
        if descriptors is None:
            return Features(np.empty((0, 2), np.float32), np.empty((0, DESCRIPTOR_BYTES), np.uint8))
        points = np.array([k.pt for k in keypoints], dtype=np.float32).reshape(-1, 2)
        return Features(points, descriptors)


def match(a: Features, b: Features, ratio: float) -> tuple[np.ndarray, np.ndarray]:
    """Hamming matches of a to b that pass the ratio test: (K, 2) points in a and (K, 2) in b."""
    if len(a.points) < KNN or len(b.points) < KNN:
        return np.empty((0, 2), np.float32), np.empty((0, 2), np.float32)
    pairs = cv2.BFMatcher(cv2.NORM_HAMMING).knnMatch(a.descriptors, b.descriptors, k=KNN)
    good = [p[0] for p in pairs if len(p) == KNN and p[0].distance < ratio * p[1].distance]
    index_a = np.array([m.queryIdx for m in good], dtype=np.int64)
    index_b = np.array([m.trainIdx for m in good], dtype=np.int64)
    return a.points[index_a], b.points[index_b]


def _recover(E: np.ndarray, pts_a: np.ndarray, pts_b: np.ndarray, K: np.ndarray, inlier_mask: np.ndarray,
             max_depth: float) -> tuple[int, np.ndarray, np.ndarray, np.ndarray]:
    """Best decomposition over the 3x3 candidates stacked in E ((3k, 3)): (points in front and nearer than
    `max_depth` baselines, R, t, that E)."""
    best: tuple[int, np.ndarray, np.ndarray, np.ndarray] = (-1, np.eye(3), np.zeros(3), E[:3])
    for candidate in np.split(E, len(E) // 3):
        good, R, t, _, _ = cv2.recoverPose(candidate, pts_a, pts_b, K, distanceThresh=max_depth,
                                           mask=inlier_mask.copy())
        if good > best[0]:
            best = (int(good), R, t.ravel(), candidate)
    return best


def smallest_rotation(E: np.ndarray) -> np.ndarray:
    """(3, 3) the rotation of the two that a (3, 3) essential matrix admits with the smaller angle.

    Without parallax the cheirality test cannot choose; the other rotation differs by a half turn about
    the translation axis, far from any frame-to-frame motion of a video.
    """
    R1, R2, _ = cv2.decomposeEssentialMat(E)
    return max((R1, R2), key=np.trace)  # the larger trace, the smaller angle


def _essential(pts_a: np.ndarray, pts_b: np.ndarray, K: np.ndarray,
               config: BaselineConfig) -> tuple[np.ndarray | None, np.ndarray | None] | None:
    """`cv2.findEssentialMat` by MAGSAC++ (a RANSAC): ((3k, 3) candidates or None, (K, 1) uint8 inlier mask or
    None), or None when the solver fails."""
    try:
        return cv2.findEssentialMat(pts_a, pts_b, K, method=ESSENTIAL_METHOD, prob=config.ransac_confidence,
                                    threshold=config.ransac_threshold)
    except cv2.error:  # the five-point solver raises on degenerate samples (e.g. all points near one line)
        return None


def estimate_motion(a: Features, b: Features, K: np.ndarray, config: BaselineConfig) -> PairMotion:
    """Relative motion of camera b with respect to camera a from their features; K (3, 3) intrinsics."""
    if min(len(a.points), len(b.points)) < config.min_matches:
        return PairMotion(Status.FEW_FEATURES)
    pts_a, pts_b = match(a, b, config.ratio)
    n = len(pts_a)
    if n < config.min_matches:
        return PairMotion(Status.FEW_MATCHES, matches=n)
    solved = _essential(pts_a, pts_b, K, config)
    if solved is None:
        return PairMotion(Status.DEGENERATE, matches=n)
    E, mask = solved
    inliers = 0 if mask is None else int(mask.sum())
    if E is None or mask is None or E.shape[1:] != (3,) or inliers < config.min_inliers:  # no mask: 0 inliers
        return PairMotion(Status.FEW_INLIERS, matches=n, inliers=inliers)
    good, R, t, E = _recover(E, pts_a, pts_b, K, mask, config.max_depth)
    if good < max(config.min_inliers, config.min_in_front * inliers):
        return PairMotion(Status.ROTATION_ONLY, smallest_rotation(E), np.zeros(3), n, inliers)
    return PairMotion(Status.OK, R, t / np.linalg.norm(t), n, good)


def step_pose(R: np.ndarray, t: np.ndarray, length: float) -> np.ndarray:
    """(4, 4) motion `T_{a,b} = inv(T_w_a) @ T_w_b` of `x_b = R x_a + t`, translation scaled to `length`."""
    T = np.eye(4)
    T[:3, :3] = R.T
    T[:3, 3] = -R.T @ t * length
    return T


def step_of(motion: PairMotion, last_good: PairMotion | None, policy: str, length: float) -> np.ndarray:
    """(4, 4) motion of a frame pair: its own when tracked, else the lost-frame policy's.

    A rotation-only pair takes the translation direction of `last_good` (the last `Status.OK` pair), none
    before it. `constant_velocity` repeats the rotation and translation direction of `last_good` at this
    pair's ground-truth `length`; `identity`, and a loss before any tracked pair, give no motion.
    """
    if motion.status is Status.ROTATION_ONLY and last_good is not None:
        assert motion.R is not None and last_good.t is not None  # a measured motion has R and t
        return step_pose(motion.R, last_good.t, length)
    if motion.status in TRACKED:
        assert motion.R is not None and motion.t is not None
        return step_pose(motion.R, motion.t, length)
    if policy == "constant_velocity" and last_good is not None:
        assert last_good.R is not None and last_good.t is not None
        return step_pose(last_good.R, last_good.t, length)
    return np.eye(4)


def gt_step_lengths(poses: np.ndarray) -> np.ndarray:
    """(N - 1,) norms of the ground-truth relative translations of (N, 4, 4) poses."""
    return np.linalg.norm(core_poses.relative_poses(poses)[:, :3, 3], axis=-1)


def _grey(rgb: np.ndarray) -> np.ndarray:
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


def run_baseline(sequence: Sequence, size: tuple[int, int] | None = None,
                 config: BaselineConfig | None = None) -> BaselineResult:
    """Track a sequence frame pair by frame pair.

    Args:
        sequence: a sequence with ground-truth poses (they give frame 0 and the scale of each step).
        size: (H, W) to track at (intrinsics scaled accordingly); the native size when None.
        config: options; `BaselineConfig()` when None.

    Returns:
        The `BaselineResult`, N poses for the N frames.
    """
    config = config or BaselineConfig()
    if sequence.poses is None:
        raise DataError(f"sequence {sequence.name}: the baseline takes its scale from the ground truth, "
                        "which this sequence does not have")
    if len(sequence) < 2:
        raise DataError(f"sequence {sequence.name}: needs at least 2 frames, has {len(sequence)}")
    reader = SequenceReader(sequence, size)
    K = reader.intrinsics.double().numpy()
    extract = FeatureExtractor(config)
    lengths = gt_step_lengths(sequence.poses)
    n = len(sequence)
    poses = np.empty((n, 4, 4))
    poses[0] = sequence.poses[0]
    status, matches, inliers = [Status.FIRST], np.zeros(n, np.int64), np.zeros(n, np.int64)
    start = time.perf_counter()
    previous = extract(_grey(reader.frame(0)))
    last_good: PairMotion | None = None
    for i in range(1, n):
        current = extract(_grey(reader.frame(i)))
        motion = estimate_motion(previous, current, K, config)
        status.append(motion.status)
        matches[i], inliers[i] = motion.matches, motion.inliers
        if motion.status is Status.OK:
            last_good = motion
        poses[i] = poses[i - 1] @ step_of(motion, last_good, config.lost_policy, float(lengths[i - 1]))
        previous = current
    seconds = time.perf_counter() - start
    return BaselineResult(sequence.name, sequence.dataset, poses, np.asarray(sequence.timestamps, np.float64),
                          status, np.concatenate([[0.0], lengths]), matches, inliers, seconds, config)


def relative_errors(est: np.ndarray, gt: np.ndarray) -> dict[str, float]:
    """Frame-to-frame errors of (N, 4, 4) estimated against ground-truth poses.

    Returns:
        `rot_mean`, `rot_max` (deg, angle of `inv(est_rel) @ gt_rel`), `trans_mean` (m, norm of its
        translation), `dir_median` (deg, angle between the translations) over the `dir_pairs` steps that
        move more than `MIN_MOTION` in both.
    """
    e, g = core_poses.relative_poses(est), core_poses.relative_poses(gt)
    E = core_poses.inverse(e) @ g
    rot = np.degrees(core_poses.rotation_angle(E))
    te, tg = e[:, :3, 3], g[:, :3, 3]
    ne, ng = np.linalg.norm(te, axis=-1), np.linalg.norm(tg, axis=-1)
    moving = (ng > MIN_MOTION) & (ne > MIN_MOTION)
    cos = np.clip(np.sum(te[moving] * tg[moving], axis=-1) / (ne[moving] * ng[moving]), -1.0, 1.0)
    direction = np.degrees(np.arccos(cos))
    return {
        "rot_mean": float(rot.mean()),
        "rot_max": float(rot.max()),
        "trans_mean": float(np.linalg.norm(E[:, :3, 3], axis=-1).mean()),
        "dir_median": float(np.median(direction)) if len(direction) else math.nan,
        "dir_pairs": len(direction),
    }


def trajectory_of(result: BaselineResult) -> Trajectory:
    return Trajectory(torch.from_numpy(result.poses), torch.from_numpy(result.timestamps))


def evaluate(result: BaselineResult, sequence: Sequence) -> dict:
    """Metrics of a result: `relative` (frame-to-frame errors) and the dataset's own (`dvo.evaluation`).

    KITTI: drift `t_rel`, `r_rel` (nan without any 100 m segment) and ATE, no alignment (the scale is the
    ground truth's). TUM: ATE (SE(3)-aligned, as `evaluate_ate.py`) and RPE over 1 s.
    """
    assert sequence.poses is not None  # `run_baseline`, which gave `result`, requires them
    gt = Trajectory(torch.from_numpy(sequence.poses), torch.from_numpy(np.asarray(sequence.timestamps)))
    est = trajectory_of(result)
    official = evaluate_kitti(gt, est) if profile(result.dataset).evaluation is DRIFT else evaluate_tum(gt, est)
    return {"relative": relative_errors(result.poses, sequence.poses), **official}


def write_result(out: Path, result: BaselineResult, metrics: dict) -> None:
    """`out/<seq>.txt` (KITTI or TUM trajectory) and `out/<seq>.json` (summary and metrics)."""
    profile(result.dataset).trajectory.write(inside(out, out / f"{result.name}.txt"), trajectory_of(result))
    write_json(out / f"{result.name}.json", {**result.summary(), "metrics": metrics})


def _cell(value: float | None, digits: int) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.{digits}f}"


def results_table(rows: list[tuple[BaselineResult, dict]], dataset: str) -> Table:
    """One row per sequence: lost frames, frame-to-frame errors, the dataset's metrics, runtime."""
    if profile(dataset).evaluation is DRIFT:
        official = [("t_rel\n[%]", "t_rel"), ("r_rel\n[deg/100m]", "r_rel")]
    else:
        official = [("RPE t\n[m/s]", "rpe_trans"), ("RPE r\n[deg]", "rpe_rot")]
    table = Table(title=f"{dataset.upper()} classic baseline (features + essential matrix, ground-truth scale)")
    table.add_column("Sequence", no_wrap=True)
    headers = ["frames", "lost", "longest\nlost", "rot.\nonly", "track", "rot err\n[deg/fr]", "dir err\n[deg]",
               *(h for h, _ in official), "ATE\n[m]", "ms/\nframe"]
    for header in headers:
        table.add_column(escape(header), justify="right")
    for result, metrics in rows:
        rel = metrics["relative"]
        table.add_row(result.name, str(len(result.status)), str(result.n_lost), str(result.longest_lost),
                      str(result.status.count(Status.ROTATION_ONLY)), "X" if result.lost_track else "ok",
                      _cell(rel["rot_mean"], 3), _cell(rel["dir_median"], 1),
                      *(_cell(metrics[k], 3) for _, k in official), _cell(metrics["ate"], 3),
                      f"{1000 * result.seconds_per_frame:.0f}")
    return table
