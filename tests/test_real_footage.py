"""The real-footage check: `footage_figures` on known motions, and `dvo.real_footage` on the real samples of
../shared/data (KITTI 06, TUM fr1/rpy) with a tiny trained network, its untrained twin and the baseline."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch
from rich.console import Console

from dvo.core.motion import FOOTAGE_FIGURES, footage_figures
from dvo.core.poses import make_pose
from dvo.inference import load_network
from dvo.real_footage import REAL_SAMPLES, check, real_table, untrained_twin


def _drive(speeds: np.ndarray, yaw_rates: np.ndarray) -> np.ndarray:
    """(N+1, 4, 4) poses of a car stepping `speeds[i]` metres along its heading, then turning `yaw_rates[i]`."""
    poses = [np.eye(4)]
    for v, w in zip(speeds, yaw_rates, strict=True):
        c, s = math.cos(w), math.sin(w)
        R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
        poses.append(poses[-1] @ make_pose(R, np.array([0.0, 0.0, v])))
    return np.stack(poses)


def test_footage_figures_read_the_share_of_speed_and_turn() -> None:
    rng = np.random.default_rng(0)
    speeds, yaw = rng.uniform(0.8, 1.2, 60), np.radians(np.sin(np.linspace(0, 3, 60)) * 2)
    gt, half = _drive(speeds, yaw), _drive(0.5 * speeds, 0.5 * yaw)
    stamps = np.arange(61) / 10.0
    figures = footage_figures(half, gt, stamps)
    assert set(figures) == set(FOOTAGE_FIGURES)
    assert figures["speed_ratio"] == pytest.approx(0.5)
    assert figures["turn_ratio"] == pytest.approx(0.5, rel=1e-6)
    assert figures["turn_deg"] == pytest.approx(0.5 * figures["gt_turn_deg"], rel=1e-6)
    assert figures["rotation_ratio"] == pytest.approx(0.5, rel=1e-6)
    assert figures["speed_spread"] == pytest.approx(figures["gt_speed_spread"])
    assert figures["rot_corr"] == pytest.approx(1.0) and figures["yaw_corr"] == pytest.approx(1.0)
    assert figures["rpe_trans"] > 1.0  # half of about 10 m driven in a second is missing
    exact = footage_figures(gt, gt, stamps)
    assert exact["speed_ratio"] == pytest.approx(1.0) and exact["rpe_trans"] == pytest.approx(0.0, abs=1e-9)


def test_a_straight_road_has_no_turn_ratio() -> None:
    """A turn ratio of a road that turns less than 5 degrees would be a ratio of noise: nan, the degrees stay."""
    speeds = np.full(40, 1.2)
    figures = footage_figures(_drive(speeds, np.full(40, 0.002)), _drive(speeds, np.full(40, 0.0005)),
                              np.arange(41) / 10.0)
    assert math.isnan(figures["turn_ratio"]) and figures["turn_deg"] == pytest.approx(math.degrees(0.08))


def test_the_untrained_twin_keeps_the_target_statistics_and_nothing_else(tiny_run: Path) -> None:
    network = load_network(tiny_run / "checkpoints" / "last.ckpt")
    twin = untrained_twin(network)
    module = network.module
    assert twin.camera == network.camera and twin.config is network.config
    twin = twin.module
    stats, twin_stats = module.network.stats.state_dict(), twin.network.stats.state_dict()
    assert all(torch.equal(stats[k], twin_stats[k]) for k in stats)
    trained, fresh = dict(module.network.named_parameters()), dict(twin.network.named_parameters())
    assert any(not torch.equal(trained[k], fresh[k]) for k in trained)
    assert not twin.training


def test_the_real_samples_through_a_network_its_twin_and_the_baseline(shared_data: Path, tiny_run: Path) -> None:
    """Both real samples get rows; KITTI's network reads KITTI 06; no TUM network: its rows are None."""
    real = check(shared_data, {"kitti": load_network(tiny_run / "checkpoints" / "last.ckpt"), "tum": None})
    assert set(real) == {s.key for s in REAL_SAMPLES}
    kitti, tum = real["kitti-06"], real["tum-fr1-rpy"]
    assert set(kitti) == {"trained", "untrained", "baseline"}
    assert kitti["trained"]["gt_turn_deg"] == pytest.approx(-0.966, abs=0.01)  # the real sample's truth
    assert kitti["trained"]["gt_speed_spread"] < 0.01  # 1.197 +- 0.005 m per frame
    assert kitti["trained"]["speed_ratio"] > 0 and kitti["untrained"]["speed_ratio"] > 0
    assert kitti["baseline"]["speed_ratio"] == pytest.approx(1.0)  # its step lengths are the truth's
    assert tum["trained"] is None and tum["untrained"] is None
    assert tum["baseline"]["rot_corr"] > 0.7  # the classic method reads fr1/rpy's rotation
    console = Console(width=200, record=True)
    console.print(real_table(real))
    text = console.export_text()
    assert "kitti-06" in text and "trained: not available" in text and "speed x truth" in text
