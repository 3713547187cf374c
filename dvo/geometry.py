"""SE(3) and SO(3) on batched tensors.

Every function takes tensors of any leading shape `(...)`: poses are `(..., 4, 4)` homogeneous
matrices, rotations `(..., 3, 3)`, pose vectors `(..., 6)`. Names follow the frame convention of
kornia's `linalg.py`: `T_w_c` maps camera coordinates to world coordinates, and the relative motion
from frame i to frame j is `T_i_j = inv(T_w_i) @ T_w_j`.

Two 6-vector parametrisations are provided (see docs/architecture.md):

* the **pose vector** `v = (p, phi)`: translation `p` and axis-angle rotation `phi`,
  `T = [[exp(phi^), p], [0, 1]]` (`pose_from_vec` / `vec_from_pose`); the network and the paper's
  losses use it because they compare translations and rotations directly;
* the **twist** `xi = (rho, omega)` of the Lie algebra se(3), `T = exp(xi^)` with translation
  `V(omega) @ rho` (`se3_exp` / `se3_log`).

Why not kornia's `So3` / `Se3` (0.9.2): they are as exact and take any leading shape, but slower at the
network's sizes. Measured side by side (`python -m benchmarks geometry`, float32, one CPU thread): kornia
takes 2.2x (so3_exp), 2.1x (se3_exp), 1.9x (so3_log) and 1.8x (se3_log) our time on the 40 motions of a
training batch, 1.6x / 1.6x / 1.0x / 1.2x on 4,500 poses; exp agrees to float32 rounding everywhere (random
angles, 1e-7 rad, pi - 1e-4). Inverse and composition of pose matrices through `Se3.from_matrix` (quaternions
and back) take 17x / 60x our time at 40 poses, 9x / 20x at 4,500, for no gain in precision. kornia's log
(through quaternions) is the more precise within about 0.1 rad of pi in float32: 3.9e-7 against our 1.9e-5 rad
at pi - 3e-3, where arccos is ill-conditioned just outside our near-pi branch; relative motions between frames
are far from pi. Every coefficient here switches to its
Taylor series below `_SMALL_ANGLE`, so values and gradients stay finite at and near zero rotation (tests run
`gradcheck` there). kornia is used for the quaternion conversions, where its implementation (Shepperd's
method) is correct for every rotation.
"""

from __future__ import annotations

import math

import torch
from kornia.geometry import conversions as kconv

from dvo.core.align import AlignMode as AlignMode  # re-exported for callers that import it from here

_SMALL_ANGLE = 1e-3  # below this angle (rad) Rodrigues' coefficients use their Taylor series
_NEAR_PI = 1e-3  # within this of pi, so3_log reads the axis from R + R^T (sin(theta) is ~0)


def _check_last(x: torch.Tensor, shape: tuple[int, ...], name: str) -> None:
    if tuple(x.shape[x.dim() - len(shape) :]) != shape or x.dim() < len(shape):
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, shape))}), got {tuple(x.shape)}")


def skew(w: torch.Tensor) -> torch.Tensor:
    """Skew-symmetric matrix `w^` with `w^ @ v = w x v`.

    Args:
        w: (..., 3).

    Returns:
        (..., 3, 3).
    """
    _check_last(w, (3,), "w")
    x, y, z = w.unbind(-1)
    o = torch.zeros_like(x)
    return torch.stack([o, -z, y, z, o, -x, -y, x, o], dim=-1).reshape(*w.shape[:-1], 3, 3)


def _safe_angle(w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """theta = |w| and theta^2 for the exact branch (1 where the angle is small, so that no 0/0 reaches
    the backward pass of `torch.where`), the true theta^2 for the Taylor branch, and the small mask."""
    theta2 = (w * w).sum(-1)
    small = theta2 < _SMALL_ANGLE**2
    safe2 = torch.where(small, torch.ones_like(theta2), theta2)
    return torch.sqrt(safe2), safe2, theta2, small


def _rodrigues_coefficients(w: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """A = sin(t)/t, B = (1 - cos(t))/t^2, C = (t - sin(t))/t^3 for t = |w|, each (...)."""
    theta, safe2, theta2, small = _safe_angle(w)
    a = torch.where(small, 1 - theta2 / 6 + theta2**2 / 120, torch.sin(theta) / theta)
    b = torch.where(small, 0.5 - theta2 / 24 + theta2**2 / 720, (1 - torch.cos(theta)) / safe2)
    c = torch.where(small, 1 / 6 - theta2 / 120 + theta2**2 / 5040, (theta - torch.sin(theta)) / (safe2 * theta))
    return a, b, c


def so3_exp(phi: torch.Tensor) -> torch.Tensor:
    """Rotation matrix of an axis-angle vector (Rodrigues' formula).

    `R = I + A phi^ + B (phi^)^2`, A = sin(t)/t, B = (1 - cos t)/t^2, t = |phi|.

    Args:
        phi: (..., 3) axis-angle, radians.

    Returns:
        (..., 3, 3) rotation matrices.
    """
    _check_last(phi, (3,), "phi")
    a, b, _ = _rodrigues_coefficients(phi)
    K = skew(phi)
    eye = torch.eye(3, dtype=phi.dtype, device=phi.device).expand_as(K)
    return eye + a[..., None, None] * K + b[..., None, None] * (K @ K)


def so3_log(R: torch.Tensor) -> torch.Tensor:
    """Axis-angle vector of a rotation matrix, the inverse of `so3_exp` for angles in [0, pi].

    Args:
        R: (..., 3, 3) rotation matrices.

    Returns:
        (..., 3) axis-angle, radians.
    """
    _check_last(R, (3, 3), "R")
    cos = ((R[..., 0, 0] + R[..., 1, 1] + R[..., 2, 2] - 1) / 2).clamp(-1.0, 1.0)
    vee = torch.stack([R[..., 2, 1] - R[..., 1, 2], R[..., 0, 2] - R[..., 2, 0], R[..., 1, 0] - R[..., 0, 1]], -1)
    # theta = atan2(sin, cos) with sin = |vee| / 2 is accurate at every angle, unlike arccos near 0 and pi.
    sin2 = (vee * vee).sum(-1) / 4
    tiny = sin2 < torch.finfo(R.dtype).tiny
    sin_safe = torch.sqrt(torch.where(tiny, torch.ones_like(sin2), sin2))
    theta = torch.atan2(torch.where(tiny, torch.zeros_like(sin2), sin_safe), cos)
    small = theta < _SMALL_ANGLE
    near_pi = theta > math.pi - _NEAR_PI
    # Generic branch: phi = theta / (2 sin theta) * vee.
    generic = vee * (theta / (2 * torch.where(small | near_pi, torch.ones_like(sin_safe), sin_safe)))[..., None]
    # Small angles: theta / sin(theta) = 1 + theta^2 / 6, with theta^2 = 2 (1 - cos theta) + O(theta^4)
    # taken from the trace, so no arccos (whose derivative is infinite at the identity) is involved.
    taylor = vee * (0.5 * (1 + (1 - cos) / 3))[..., None]
    # Near pi: R + R^T = 2 cos(t) I + 2 (1 - cos t) a a^T, read the axis from the largest diagonal entry.
    S = (R + R.transpose(-1, -2)) / 2 - cos[..., None, None] * torch.eye(3, dtype=R.dtype, device=R.device)
    diag = torch.diagonal(S, dim1=-2, dim2=-1)
    k = diag.argmax(-1, keepdim=True)
    col = torch.gather(S, -1, k[..., None, :].expand(*S.shape[:-1], 1)).squeeze(-1)
    axis = col / col.norm(dim=-1, keepdim=True).clamp_min(1e-12)
    axis = axis * torch.where((axis * vee).sum(-1, keepdim=True) < 0, -1.0, 1.0).to(R.dtype)
    pi_branch = axis * theta[..., None]
    out = torch.where(small[..., None], taylor, generic)
    return torch.where(near_pi[..., None], pi_branch, out)


def make_pose(R: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Homogeneous matrix from rotation and translation.

    Args:
        R: (..., 3, 3).
        t: (..., 3).

    Returns:
        (..., 4, 4).
    """
    _check_last(R, (3, 3), "R")
    _check_last(t, (3,), "t")
    top = torch.cat([R, t[..., None]], dim=-1)
    bottom = torch.zeros(*top.shape[:-2], 1, 4, dtype=R.dtype, device=R.device)
    bottom[..., 0, 3] = 1
    return torch.cat([top, bottom], dim=-2)


def pose_from_vec(v: torch.Tensor) -> torch.Tensor:
    """Pose of a pose vector `(p, phi)`: translation p, axis-angle phi.

    Args:
        v: (..., 6).

    Returns:
        (..., 4, 4).
    """
    _check_last(v, (6,), "v")
    return make_pose(so3_exp(v[..., 3:]), v[..., :3])


def vec_from_pose(T: torch.Tensor) -> torch.Tensor:
    """Pose vector `(p, phi)` of a pose; inverse of `pose_from_vec`.

    Args:
        T: (..., 4, 4).

    Returns:
        (..., 6).
    """
    _check_last(T, (4, 4), "T")
    return torch.cat([T[..., :3, 3], so3_log(T[..., :3, :3])], dim=-1)


def se3_exp(xi: torch.Tensor) -> torch.Tensor:
    """Exponential map of se(3): `T = exp(xi^)` with `xi = (rho, omega)`.

    `R = so3_exp(omega)`, `t = V rho`, `V = I + B omega^ + C (omega^)^2` (Barfoot, eq. 7.86).

    Args:
        xi: (..., 6) twist (translation part first).

    Returns:
        (..., 4, 4).
    """
    _check_last(xi, (6,), "xi")
    rho, omega = xi[..., :3], xi[..., 3:]
    _, b, c = _rodrigues_coefficients(omega)
    K = skew(omega)
    eye = torch.eye(3, dtype=xi.dtype, device=xi.device).expand_as(K)
    V = eye + b[..., None, None] * K + c[..., None, None] * (K @ K)
    return make_pose(so3_exp(omega), (V @ rho[..., None])[..., 0])


def se3_log(T: torch.Tensor) -> torch.Tensor:
    """Logarithm of SE(3), the inverse of `se3_exp`.

    `V^-1 = I - omega^/2 + (1/t^2)(1 - A/(2B)) (omega^)^2`.

    Args:
        T: (..., 4, 4).

    Returns:
        (..., 6) twist `(rho, omega)`.
    """
    _check_last(T, (4, 4), "T")
    omega = so3_log(T[..., :3, :3])
    _, safe2, theta2, small = _safe_angle(omega)
    a, b, _ = _rodrigues_coefficients(omega)
    d = torch.where(small, 1 / 12 + theta2 / 720, (1 - a / (2 * b)) / safe2)
    K = skew(omega)
    eye = torch.eye(3, dtype=T.dtype, device=T.device).expand_as(K)
    V_inv = eye - K / 2 + d[..., None, None] * (K @ K)
    return torch.cat([(V_inv @ T[..., :3, 3:4])[..., 0], omega], dim=-1)


def inverse(T: torch.Tensor) -> torch.Tensor:
    """Inverse of rigid transforms, `[R^T, -R^T t]`.

    Args:
        T: (..., 4, 4).

    Returns:
        (..., 4, 4).
    """
    _check_last(T, (4, 4), "T")
    R_t = T[..., :3, :3].transpose(-1, -2)
    return make_pose(R_t, -(R_t @ T[..., :3, 3:4])[..., 0])


def compose(T_a_b: torch.Tensor, T_b_c: torch.Tensor) -> torch.Tensor:
    """`T_a_c = T_a_b @ T_b_c`, broadcasting leading dimensions.

    Args:
        T_a_b: (..., 4, 4).
        T_b_c: (..., 4, 4).

    Returns:
        (..., 4, 4).
    """
    _check_last(T_a_b, (4, 4), "T_a_b")
    _check_last(T_b_c, (4, 4), "T_b_c")
    return T_a_b @ T_b_c


def relative_poses(T_w_c: torch.Tensor) -> torch.Tensor:
    """Motions between consecutive poses of a sequence, `T_{i,i+1} = inv(T_w_i) @ T_w_{i+1}`.

    Args:
        T_w_c: (..., N, 4, 4) absolute poses.

    Returns:
        (..., N-1, 4, 4).
    """
    _check_last(T_w_c, (4, 4), "T_w_c")
    return inverse(T_w_c[..., :-1, :, :]) @ T_w_c[..., 1:, :, :]


def integrate(T_rel: torch.Tensor, origin: torch.Tensor | None = None) -> torch.Tensor:
    """Absolute poses from consecutive motions: `T_w_0 = origin`, `T_w_{i+1} = T_w_i @ T_{i,i+1}`.

    The inverse of `relative_poses`. A parallel prefix product (Hillis-Steele): log2(N) batched
    matrix products instead of N sequential ones.

    Args:
        T_rel: (..., N-1, 4, 4).
        origin: (..., 4, 4) pose of frame 0; identity when None.

    Returns:
        (..., N, 4, 4).
    """
    _check_last(T_rel, (4, 4), "T_rel")
    if origin is None:
        origin = torch.eye(4, dtype=T_rel.dtype, device=T_rel.device).expand(*T_rel.shape[:-3], 4, 4)
    prefix = T_rel
    n = prefix.shape[-3]
    step = 1
    while step < n:
        # prefix[i] <- prefix[i - step] @ prefix[i] for i >= step.
        head = prefix[..., :step, :, :]
        tail = prefix[..., : n - step, :, :] @ prefix[..., step:, :, :]
        prefix = torch.cat([head, tail], dim=-3)
        step *= 2
    return torch.cat([origin[..., None, :, :], origin[..., None, :, :] @ prefix], dim=-3)


def rotmat_to_quat(R: torch.Tensor, order: str = "xyzw") -> torch.Tensor:
    """Unit quaternion of a rotation matrix, with non-negative scalar part.

    Args:
        R: (..., 3, 3).
        order: "xyzw" or "wxyz".

    Returns:
        (..., 4).
    """
    _check_last(R, (3, 3), "R")
    q = kconv.rotation_matrix_to_quaternion(R.reshape(-1, 3, 3).contiguous()).reshape(*R.shape[:-2], 4)
    q = q * torch.where(q[..., :1] < 0, -1.0, 1.0).to(q.dtype)
    return q if order == "wxyz" else _from_wxyz(q, order)


def _to_wxyz(q: torch.Tensor, order: str) -> torch.Tensor:
    if order == "wxyz":
        return q
    if order == "xyzw":
        return torch.cat([q[..., 3:], q[..., :3]], dim=-1)
    raise ValueError(f"quaternion order must be 'xyzw' or 'wxyz', got {order!r}")


def _from_wxyz(q: torch.Tensor, order: str) -> torch.Tensor:
    if order == "xyzw":
        return torch.cat([q[..., 1:], q[..., :1]], dim=-1)
    return _to_wxyz(q, order)


def _axis_rotation(angle: torch.Tensor, axis: str) -> torch.Tensor:
    """(..., 3, 3) rotation by `angle` (...) about the coordinate axis 'x', 'y' or 'z'."""
    c, s = torch.cos(angle), torch.sin(angle)
    o, i = torch.zeros_like(angle), torch.ones_like(angle)
    rows = {
        "x": [i, o, o, o, c, -s, o, s, c],
        "y": [c, o, s, o, i, o, -s, o, c],
        "z": [c, -s, o, s, c, o, o, o, i],
    }[axis]
    return torch.stack(rows, dim=-1).reshape(*angle.shape, 3, 3)


def euler_to_rotmat(angles: torch.Tensor, axes: str = "xyz") -> torch.Tensor:
    """Rotation of intrinsic Euler angles: `R = R_a0(angles[0]) @ R_a1(angles[1]) @ R_a2(angles[2])`.

    Args:
        angles: (..., 3) radians, in the order of `axes`.
        axes: three of 'x', 'y', 'z' (intrinsic, as scipy's upper-case "XYZ").

    Returns:
        (..., 3, 3).
    """
    _check_last(angles, (3,), "angles")
    if len(axes) != 3 or set(axes) - set("xyz"):
        raise ValueError(f"axes must be three of 'x', 'y', 'z', got {axes!r}")
    a0, a1, a2 = angles.unbind(-1)
    return _axis_rotation(a0, axes[0]) @ _axis_rotation(a1, axes[1]) @ _axis_rotation(a2, axes[2])


def rotmat_to_euler(R: torch.Tensor, axes: str = "xyz") -> torch.Tensor:
    """Intrinsic Euler angles of a rotation, the inverse of `euler_to_rotmat` for Tait-Bryan axes.

    The middle angle lies in [-pi/2, pi/2]; at the gimbal lock (|middle| = pi/2) the first angle is 0.

    Args:
        R: (..., 3, 3).
        axes: a permutation of "xyz".

    Returns:
        (..., 3) radians.
    """
    _check_last(R, (3, 3), "R")
    if sorted(axes) != ["x", "y", "z"]:
        raise ValueError(f"axes must be a permutation of 'xyz', got {axes!r}")
    i, j, k = ("xyz".index(a) for a in axes)
    # Sign of the permutation: +1 for cyclic orders (xyz, yzx, zxy).
    sign = 1.0 if (j - i) % 3 == 1 else -1.0
    sin_mid = (sign * R[..., i, k]).clamp(-1.0, 1.0)
    mid = torch.asin(sin_mid)
    locked = sin_mid.abs() > 1 - 1e-9
    first = torch.atan2(-sign * R[..., j, k], R[..., k, k])
    last = torch.atan2(-sign * R[..., i, j], R[..., i, i])
    # Gimbal lock: only first +- last is defined; put it all in `last`.
    last_locked = torch.atan2(sign * R[..., j, i], R[..., j, j])
    first = torch.where(locked, torch.zeros_like(first), first)
    last = torch.where(locked, last_locked, last)
    return torch.stack([first, mid, last], dim=-1)
