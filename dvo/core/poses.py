"""The SO(3)/SE(3) operations of the evaluation, on numpy arrays of any leading shape `(...)`.

The differentiable torch versions the network trains with are in `dvo.geometry`.
"""

from __future__ import annotations

import math

import numpy as np

_NEAR_PI = 1e-3  # within this of pi, `rotation_vector` reads the axis from R + R^T (sin(theta) is ~0)


def rotation_angle(R: np.ndarray) -> np.ndarray:
    """Rotation angle `arccos(clip((tr R - 1) / 2, -1, 1))` of the raw matrix, as the KITTI devkit.

    Computed in the dtype of `R` (the KITTI drift passes float32, as the devkit sums the trace).

    Args:
        R: (..., 3, 3); (..., 4, 4) poses are accepted and their rotation block used.

    Returns:
        (...) radians.
    """
    R = np.asarray(R)[..., :3, :3]
    return np.arccos(np.clip((R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1) / 2, -1, 1))


def rotation_vector(R: np.ndarray) -> np.ndarray:
    """Axis-angle vector of rotation matrices (the SO(3) logarithm), angle in [0, pi].

    `theta = atan2(|vee| / 2, (tr R - 1) / 2)` (accurate at every angle) and `phi = theta / (2 sin theta) vee`,
    with `vee = (R21 - R12, R02 - R20, R10 - R01)`; within `_NEAR_PI` of pi the axis comes from the symmetric
    part, `R + R^T = 2 cos(theta) I + 2 (1 - cos theta) a a^T`.

    Args:
        R: (..., 3, 3).

    Returns:
        (..., 3) radians.
    """
    R = np.asarray(R, dtype=np.float64)
    vee = np.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    cos = np.clip((np.trace(R, axis1=-2, axis2=-1) - 1) / 2, -1, 1)
    theta = np.arctan2(np.linalg.norm(vee, axis=-1) / 2, cos)
    near_pi = theta > math.pi - _NEAR_PI
    # theta / (2 sin theta) = 1 / (2 sinc(theta / pi)); 1/2 at theta = 0.
    phi = vee * (0.5 / np.sinc(np.where(near_pi, 0.0, theta) / math.pi))[..., None]
    if near_pi.any():
        S = (R[near_pi] + np.swapaxes(R[near_pi], -1, -2)) / 2 - cos[near_pi][:, None, None] * np.eye(3)
        k = np.argmax(np.diagonal(S, axis1=-2, axis2=-1), axis=-1)
        axis = S[np.arange(len(S)), :, k]
        axis /= np.maximum(np.linalg.norm(axis, axis=-1, keepdims=True), 1e-12)
        axis *= np.where(np.sum(axis * vee[near_pi], axis=-1, keepdims=True) < 0, -1.0, 1.0)
        phi[near_pi] = axis * theta[near_pi][:, None]
    return phi


def orthonormality_error(R: np.ndarray) -> np.ndarray:
    """Largest entry of `|R^T R - I|` and of `|det R - 1|`: 0 for a proper rotation.

    Args:
        R: (..., 3, 3).

    Returns:
        (...).
    """
    R = np.asarray(R, dtype=np.float64)
    gram = np.abs(np.swapaxes(R, -1, -2) @ R - np.eye(3)).max(axis=(-1, -2))
    return np.maximum(gram, np.abs(np.linalg.det(R) - 1))


def quat_to_rotmat(q: np.ndarray) -> np.ndarray:
    """Rotation matrix of a quaternion `x y z w` (TUM order, scalar last), normalised first.

    Args:
        q: (..., 4), not necessarily of unit norm.

    Returns:
        (..., 3, 3).
    """
    q = np.asarray(q, dtype=np.float64)
    x, y, z, w = np.moveaxis(q / np.sqrt(np.sum(q * q, axis=-1, keepdims=True)), -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(row, axis=-1) for row in rows], axis=-2)


def make_pose(R: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Homogeneous matrices from rotations (..., 3, 3) and translations (..., 3): (..., 4, 4)."""
    T = np.zeros((*np.shape(t)[:-1], 4, 4))
    T[..., :3, :3], T[..., :3, 3], T[..., 3, 3] = R, t, 1.0
    return T


def inverse(T: np.ndarray) -> np.ndarray:
    """General inverse of homogeneous transforms, `[A t; 0 1]^-1 = [A^-1, -A^-1 t; 0 1]`.

    `A` need not be orthonormal (the official tools invert stored matrices exactly, not as `[R^T, -R^T t]`):
    `A^-1` is the closed form whose rows are `(a1 x a2, a2 x a0, a0 x a1) / det A` for the columns `a_i`,
    equal to `np.linalg.inv` to rounding and four times as fast on stacks of small matrices.

    Args:
        T: (..., 4, 4) with bottom row (0, 0, 0, 1).

    Returns:
        (..., 4, 4).
    """
    T = np.asarray(T, dtype=np.float64)
    a0, a1, a2 = T[..., :3, 0], T[..., :3, 1], T[..., :3, 2]
    B = np.stack([np.cross(a1, a2), np.cross(a2, a0), np.cross(a0, a1)], axis=-2)
    A_inv = B / np.sum(a0 * B[..., 0, :], axis=-1)[..., None, None]
    return make_pose(A_inv, -(A_inv @ T[..., :3, 3:4])[..., 0])


def relative_poses(T_w_c: np.ndarray) -> np.ndarray:
    """Motions between consecutive poses, `inv(T_w_i) @ T_w_{i+1}`: (N, 4, 4) -> (N-1, 4, 4)."""
    T = np.asarray(T_w_c, dtype=np.float64)
    return inverse(T[:-1]) @ T[1:]


def scale_translations(T: np.ndarray, scale: float) -> np.ndarray:
    """Poses (..., 4, 4) with their translations multiplied by `scale` (a copy; monocular estimates)."""
    T = np.array(T, dtype=np.float64)
    T[..., :3, 3] *= scale
    return T
