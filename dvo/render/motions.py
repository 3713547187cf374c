"""Camera motions: a car-like path at 10 Hz (KITTI) and a hand-held one at about 30 Hz (TUM RGB-D).

Both return camera-to-world poses (first pose = identity) and timestamps drawn from a numpy generator,
so a motion is a function of its seed.
"""

from __future__ import annotations

import math

import numpy as np
import torch

from dvo.geometry import euler_to_rotmat, make_pose

KITTI_RATE = 10.0  # Hz
TUM_RATE = 30.0  # Hz
MAX_CAR_SPEED = 25.0  # m/s
CAR_ACCELERATION = 3.0  # m/s^2, the most the speed changes per second
TURN_SPEED = 10.0  # m/s, the most a car drives through a turn


def _smooth(rng: np.random.Generator, n: int, span: int, scale: float) -> np.ndarray:
    """(n,) zero-mean random signal smoothed over about `span` samples, std about `scale`."""
    noise = rng.standard_normal(n + 4 * span)
    kernel = np.exp(-0.5 * (np.arange(-2 * span, 2 * span + 1) / span) ** 2)
    signal = np.convolve(noise, kernel / np.sqrt((kernel**2).sum()), mode="valid")[:n]
    return scale * signal


def _poses(positions: np.ndarray, angles: np.ndarray) -> np.ndarray:
    """(N, 3) positions and (N, 3) x-y-z Euler angles -> (N, 4, 4) float64 camera-to-world poses."""
    R = euler_to_rotmat(torch.from_numpy(angles), "xyz")
    return make_pose(R, torch.from_numpy(positions)).numpy()


def car_motion(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Car-like trajectory at 10 Hz: speeds up to 25 m/s, straight stretches and turns of 30-90 degrees,
    small pitch and roll. Returns poses (n, 4, 4) float64 (first pose = identity) and timestamps (n,)."""
    dt = 1 / KITTI_RATE
    speed = np.empty(n)
    yaw_rate = np.zeros(n)
    limit = np.full(n, MAX_CAR_SPEED)
    start = 0
    while start < n:
        length = int(rng.integers(30, 90))
        if rng.random() < 0.5:  # a turn over part of the segment
            duration = int(rng.integers(20, 50))
            angle = math.radians(rng.uniform(30, 90)) * rng.choice([-1, 1])
            lo = start + int(rng.integers(0, max(1, length - duration)))
            profile = np.sin(np.linspace(0, math.pi, duration)) ** 2
            yaw_rate[lo : lo + duration] = (angle * profile / (profile.sum() * dt))[: max(0, n - lo)]
            limit[max(0, lo - 20) : lo + duration] = TURN_SPEED
        target = rng.uniform(3, MAX_CAR_SPEED)
        for i in range(start, min(n, start + length)):
            previous = speed[i - 1] if i else target
            goal = min(target, limit[i])
            speed[i] = previous + np.clip(goal - previous, -CAR_ACCELERATION * dt, CAR_ACCELERATION * dt)
        start += length
    yaw = np.concatenate([[0.0], np.cumsum(yaw_rate[:-1] * dt)])
    steps = speed[:-1, None] * dt * np.stack([np.sin(yaw[:-1]), np.zeros(n - 1), np.cos(yaw[:-1])], -1)
    positions = np.concatenate([np.zeros((1, 3)), np.cumsum(steps, axis=0)])
    wobble = math.radians(0.5)
    angles = np.stack([_smooth(rng, n, 10, wobble), yaw, _smooth(rng, n, 10, wobble)], -1)
    angles[0] = 0
    angles[:, 0] -= angles[0, 0]
    poses = _poses(positions, angles)
    return poses, np.arange(n) * dt


def handheld_motion(n: int, rng: np.random.Generator, pace: float = 1.0,
                    reach: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Hand-held trajectory at about 30 Hz: smooth 6-DoF motion inside a room with occasional abrupt
    jumps (a few cm and degrees within two frames). Returns poses (n, 4, 4) float64 and timestamps (n,).

    `pace` > 1 makes every movement that much quicker (the turns' angles kept, rotation rates x pace);
    `reach` scales the translations (their speed x pace x reach)."""
    span = max(1, round(TUM_RATE / pace))
    jumps = rng.random(n) < 1 / 100
    jump_t = np.cumsum(jumps[:, None] * rng.uniform(-0.1, 0.1, (n, 3)), axis=0)
    jump_r = np.cumsum(jumps[:, None] * np.radians(rng.uniform(-8, 8, (n, 3))), axis=0)
    positions = reach * np.stack([_smooth(rng, n, span, 0.5), _smooth(rng, n, span, 0.15),
                                  _smooth(rng, n, span, 0.5)], -1)
    angles = np.stack([_smooth(rng, n, span, math.radians(10)), _smooth(rng, n, 2 * span, math.radians(40)),
                       _smooth(rng, n, span, math.radians(8))], -1)
    positions, angles = positions + reach * jump_t, angles + jump_r
    jitter = rng.uniform(-0.002, 0.002, n)
    timestamps = np.arange(n) / TUM_RATE + jitter - jitter[0]
    return _poses(positions - positions[0], angles), timestamps


PACE = (0.4, 2.5)  # range of `varied_handheld_motion`'s pace (log-uniform): 11-70 deg/s of rotation
QUICK_PACE = (1.5, 6.0)  # and of `handheld-quick`'s: 42-170 deg/s, about fr1/rpy's quick turns (63 deg/s)
REACH = (0.1, 0.6)  # and of its reach: 0.05-0.4 m/s of translation, as TUM's hand-held sequences


def varied_handheld_motion(n: int, rng: np.random.Generator, pace_range: tuple[float, float] = PACE,
                           steady_translation: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """`handheld_motion` at a pace and reach drawn per sequence (log-uniform in `pace_range`, `REACH`): from the
    slow sweeps of TUM's fr2/desk (6 deg/s, 0.2 m/s) to the quick turns of fr1/rpy (50 deg/s, 0.06 m/s).

    `steady_translation`: the reach divided by the pace, so that a quicker pace turns faster but translates at the
    speeds of pace 1 (fr1/rpy turns at 63 deg/s and moves 0.06 m/s)."""
    pace = float(np.exp(rng.uniform(*np.log(pace_range))))
    reach = float(np.exp(rng.uniform(*np.log(REACH))))
    return handheld_motion(n, rng, pace, reach / pace if steady_translation else reach)


def quick_handheld_motion(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """`varied_handheld_motion` at a pace drawn in `QUICK_PACE` (the probe of study/real-footage/README.md)."""
    return varied_handheld_motion(n, rng, QUICK_PACE)


def quick_turns_motion(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """`quick_handheld_motion`'s turns with the translation speeds of pace 1 (`steady_translation`)."""
    return varied_handheld_motion(n, rng, QUICK_PACE, steady_translation=True)
