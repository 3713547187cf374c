"""The learning recipe: target standardisation, the standardised loss, schedules, init_from, diagnostics."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
import torch

from dvo.checkpoint import CheckpointError, load_network_weights
from dvo.cli import main
from dvo.geometry import integrate, make_pose, pose_from_vec, so3_exp, vec_from_pose
from dvo.lit.optim import OptimConfig
from dvo.metrics.motion import frame_motion, is_constant, motion_diagnostics
from dvo.model.losses import standardized_loss
from dvo.model.network import AdaptiveMemoryVO, Mode
from dvo.model.standardize import ABS_STEPS, PoseStats, pose_vectors


def _trajectory(speeds: torch.Tensor, yaws: torch.Tensor) -> torch.Tensor:
    """(N+1, 4, 4) poses of a camera driving `speeds[i]` m forward (z) and turning `yaws[i]` rad about y."""
    axis = torch.zeros(len(speeds), 3, dtype=torch.float64)
    axis[:, 1] = yaws
    t = torch.zeros(len(speeds), 3, dtype=torch.float64)
    t[:, 2] = speeds
    return integrate(make_pose(so3_exp(axis), t)[None])[0]


def _motion(T_w_c: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """`frame_motion` (numpy) of a pose tensor, as tensors."""
    speed, yaw = frame_motion(T_w_c)
    return torch.from_numpy(speed), torch.from_numpy(yaw)


def _drive(n: int = 120, seed: int = 0) -> torch.Tensor:
    g = torch.Generator().manual_seed(seed)
    speeds = 1.0 + 0.5 * torch.sin(torch.arange(n) / 7.0) + 0.05 * torch.rand(n, generator=g)
    yaws = 0.03 * torch.sin(torch.arange(n) / 11.0)
    return _trajectory(speeds.double(), yaws.double())


# ------------------------------------------------------------------------------------------ diagnostics
def test_frame_motion_reads_speed_and_yaw_of_a_known_trajectory() -> None:
    speeds, yaws = torch.tensor([1.0, 2.0, 0.5]).double(), torch.tensor([0.0, 0.1, -0.2]).double()
    speed, yaw = _motion(_trajectory(speeds, yaws))
    torch.testing.assert_close(speed, speeds)
    torch.testing.assert_close(yaw, yaws)


def test_diagnostics_tell_a_network_that_follows_the_motion_from_a_constant_one() -> None:
    gt = _drive()
    follows = motion_diagnostics(_trajectory(*(2 * m for m in _motion(gt))), gt)  # twice too fast: r = 1
    assert follows["speed_corr"] == pytest.approx(1.0) and follows["yaw_corr"] == pytest.approx(1.0)
    assert not is_constant(follows)
    n = len(gt) - 1
    constant = motion_diagnostics(_trajectory(torch.full((n,), 1.2).double(), torch.zeros(n).double()), gt)
    assert math.isnan(constant["speed_corr"]) and math.isnan(constant["yaw_corr"]) and is_constant(constant)
    shuffled = motion_diagnostics(_trajectory(*(m[torch.randperm(n)] for m in _motion(gt))), gt)
    assert abs(shuffled["speed_corr"]) < 0.5


def test_yaw_correlation_is_not_measurable_on_a_straight_sequence() -> None:
    n = 50
    straight = _trajectory(torch.linspace(0.5, 2.0, n).double(), torch.zeros(n).double())
    wobbly = _trajectory(torch.linspace(0.5, 2.0, n).double(), 1e-4 * torch.randn(n).double())
    out = motion_diagnostics(wobbly, straight)
    assert out["speed_corr"] == pytest.approx(1.0) and math.isnan(out["yaw_corr"])


# ---------------------------------------------------------------------------------------- standardisation
def test_pose_stats_fit_the_training_motion_and_round_trip() -> None:
    trajectories = [_drive(80, 0), _drive(60, 1)]
    stats = PoseStats().fit(trajectories, skips=[1])
    rel = torch.cat([pose_vectors(T, 1) for T in trajectories])
    torch.testing.assert_close(stats.rel_mean, rel.mean(0).float())
    torch.testing.assert_close(stats.rel_std, rel.std(0).float().clamp(min=1e-6))
    assert bool(stats.fitted)
    # the absolute spread grows with the step
    assert stats.abs_std[9, 4] > stats.abs_std[0, 4] and stats.abs_std[9, 2] > stats.abs_std[0, 2]
    v = torch.randn(2, ABS_STEPS + 3, 6)  # steps past ABS_STEPS reuse the last step's statistics
    torch.testing.assert_close(stats.abs_from_z(stats.abs_z(v)), v)
    torch.testing.assert_close(stats.rel_from_z(stats.rel_z(v)), v)
    torch.testing.assert_close(stats.abs_z(v)[:, -1], (v[:, -1] - stats.abs_mean[-1]) / stats.abs_std[-1])


def test_the_network_predicts_metres_through_its_statistics() -> None:
    """Heads output standardised vectors; the network's outputs are `z * std + mean`, in metres."""
    network = AdaptiveMemoryVO(mode="full", width=1 / 16, memory_size=3).eval()
    network.stats.fit([_drive(80)])
    for head in (network.tracking.se3, network.refining.se3):
        torch.nn.init.zeros_(head.fc.weight)  # z = 0: the mean motion
    out = network(torch.rand(1, 4, 3, 32, 96))
    torch.testing.assert_close(out.rel_vec[0], network.stats.rel_mean.expand(3, 6))
    torch.testing.assert_close(out.abs_vec[0], network.stats.abs_mean[:3])
    speed = out.rel_poses[0, :, :3, 3].norm(dim=-1)
    assert 0.8 < float(speed.mean()) < 1.2  # the drive's mean speed, about 1 m per frame


def test_standardized_loss_is_zero_for_the_truth_and_counts_errors_in_stds() -> None:
    network = AdaptiveMemoryVO(mode="tracking", width=1 / 16)
    stats = network.stats.fit([_drive(80)])
    poses = _drive(5)[None].float()
    rel = torch.linalg.inv(poses[:, :-1]) @ poses[:, 1:]
    rel_vec = vec_from_pose(rel)
    out = network.forward_features(torch.zeros(1, 4, network.encoder.out_channels, 1, 2))
    out.rel_vec, out.rel_poses = rel_vec, rel
    out.abs_vec, out.abs_poses = vec_from_pose(poses[:, 1:]), poses
    assert standardized_loss(out, rel, poses, stats, Mode.TRACKING)["total"] == pytest.approx(0.0, abs=1e-8)
    shifted = rel_vec.clone()
    shifted[..., 2] += stats.rel_std[2]  # one std too fast on every step
    out.rel_vec = shifted
    losses = standardized_loss(out, rel, poses, stats, Mode.TRACKING)
    assert losses["local"] == pytest.approx(1 / 6, rel=1e-4)  # mean over 6 components of (1 std)^2


def test_cosine_schedule_warms_up_and_decays_to_its_floor() -> None:
    optim = OptimConfig(lr=1e-3, optimizer="adamw", schedule="cosine", warmup_steps=10, min_lr_ratio=0.1)
    assert optim.factor(0, 100) == pytest.approx(0.1)
    assert optim.factor(9, 100) == pytest.approx(1.0)
    assert optim.factor(55, 100) == pytest.approx(0.55, abs=0.01)
    assert optim.factor(100, 100) == pytest.approx(0.1)
    step = OptimConfig(lr=1e-4, decay_every=10, decay=0.5)
    assert step.factor(25, 100) == pytest.approx(0.25)


# ----------------------------------------------------------------------------------------------- init_from
def _fit(args: list[str], name: str, *extra: str) -> Path:
    assert main(["fit", *args, "--name", name, *extra]) == 0
    return Path(args[args.index("--runs_dir") + 1]) / name


def test_init_from_starts_a_new_stage_from_another_runs_weights(tiny_fit_args) -> None:
    source = _fit(tiny_fit_args, "stage1", "--model.init_args.network.init_args.mode", "tracking",
                  "--trainer.max_steps", "3")
    stage2 = _fit(tiny_fit_args, "stage2", "--model.init_args.init_from", str(source), "--trainer.max_steps", "2")
    results = json.loads((stage2 / "results.json").read_text())
    assert results["fit"]["global_step"] == 2  # a new stage counts from 0, unlike resuming
    assert "time_to_accuracy" in results["fit"]
    a = torch.load(source / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    b = torch.load(stage2 / "checkpoints" / "last.ckpt", weights_only=True)["state_dict"]
    for key in ("network.stats.rel_mean", "network.stats.abs_std"):  # the statistics travel with the weights
        torch.testing.assert_close(a[key], b[key])
    assert any(k.startswith("network.refining.") for k in b) and not any(k.startswith("network.refining.") for k in a)
    stats = json.loads((stage2 / "target_stats.json").read_text())
    assert stats["rel_mean"] == pytest.approx(a["network.stats.rel_mean"].tolist())


def test_init_from_names_the_tensors_that_do_not_fit(tiny_fit_args, tmp_path) -> None:
    source = _fit(tiny_fit_args, "full", "--trainer.max_steps", "1")
    with pytest.raises(CheckpointError, match=r"tensors the network lacks: .*refining\."):
        load_network_weights(AdaptiveMemoryVO(mode="tracking", width=1 / 16), source)
    with pytest.raises(CheckpointError, match=r"tensors of another shape: encoder\.conv1\.0\.weight"):
        load_network_weights(AdaptiveMemoryVO(mode="full", width=1 / 8), source / "checkpoints" / "last.ckpt")
    with pytest.raises(CheckpointError, match="not found"):
        load_network_weights(AdaptiveMemoryVO(width=1 / 16), tmp_path / "nothing.ckpt")
    weights_only = tmp_path / "plain.ckpt"
    torch.save({"state_dict": {"encoder.conv1.0.weight": torch.zeros(1)}}, weights_only)
    with pytest.raises(CheckpointError, match="no network weights"):
        load_network_weights(AdaptiveMemoryVO(width=1 / 16), weights_only)


def test_init_from_a_missing_run_fails_with_the_path(tiny_fit_args, tmp_path, capsys) -> None:
    assert main(["fit", *tiny_fit_args, "--name", "x", "--model.init_args.init_from", str(tmp_path / "gone")]) == 2
    assert "gone: checkpoint file not found" in capsys.readouterr().err


def test_relative_pose_vectors_match_pose_from_vec() -> None:
    T = _drive(10)
    torch.testing.assert_close(pose_from_vec(pose_vectors(T, 2)), torch.linalg.inv(T[:-2]) @ T[2:])
