"""SE(3) and SO(3) on batched tensors, through kornia's Lie groups (`kornia.geometry.liegroup`).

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

exp and log are kornia's `So3` / `Se3` (unit quaternions underneath), from and back to the matrices the callers
hold. Their series below 0.5 rad keep values and gradients finite at and near zero rotation (the tests run
`gradcheck` there), and the logarithm measures the angle with atan2, accurate at every angle: float32 against
float64 on 1,000 random poses, so3_log is within 3.9e-7 rad and se3_log within 6.1e-7, where the hand-written
Rodrigues maps this module had before (commit 999b54d) were off by 1.9e-5 and 5.4e-4 (`python -m benchmarks
geometry`, benchmarks/results.md). A whole training step of the demo preset on its rendered data (batch,
augmentation, forward, loss, backward, AdamW; one thread) took 0.90-1.07x the time of those maps across four runs
of 9-15 interleaved steps on the shared 2-core machine: no difference within its noise.
Inverse and composition stay the matrix forms `[R^T, -R^T t]` and `@`: kornia's (`Se3.from_matrix`, an `nn.Module`
and quaternions a call, then `.matrix()`) take 18x / 62x their time on 40 poses and make a demo training step
1.29x as long (benchmarks/bench_geometry.py; 1.14-1.37x in three runs on the rendered data), for float32 errors
of the same size (6.2e-7 and 8.8e-7 against 3.6e-7 and 5.3e-7). kornia's `Se3` makes a translation taking no part
in autograd an `nn.Parameter`; `_graph_for` keeps autograd off unless an input needs it, so plain tensors give
plain results. kornia is also used for the quaternion conversions, where its implementation (Shepperd's method) is
correct for every rotation.
"""

from __future__ import annotations

import torch
from kornia.geometry import conversions as kconv
from kornia.geometry.liegroup import Se3, So3

from dvo.core.align import AlignMode as AlignMode  # re-exported for callers that import it from here


def _check_last(x: torch.Tensor, shape: tuple[int, ...], name: str) -> None:
    if tuple(x.shape[x.dim() - len(shape) :]) != shape or x.dim() < len(shape):
        raise ValueError(f"{name} must have shape (..., {', '.join(map(str, shape))}), got {tuple(x.shape)}")


def _graph_for(*inputs: torch.Tensor) -> torch.autograd.grad_mode.set_grad_enabled:
    """Autograd on where it is on and an input requires grad: kornia's `Se3` turns a translation that takes no part
    in autograd into an `nn.Parameter`, which would make the results of plain tensors require grad."""
    return torch.set_grad_enabled(torch.is_grad_enabled() and any(x.requires_grad for x in inputs))


def skew(w: torch.Tensor) -> torch.Tensor:
    """Skew-symmetric matrix `w^` with `w^ @ v = w x v` (kornia's `So3.hat`).

    Args:
        w: (..., 3).

    Returns:
        (..., 3, 3).

    Example:
        >>> skew(torch.tensor([1.0, 2.0, 3.0]))
        tensor([[ 0., -3.,  2.],
                [ 3.,  0., -1.],
                [-2.,  1.,  0.]])
    """
    _check_last(w, (3,), "w")
    return So3.hat(w)


def so3_exp(phi: torch.Tensor) -> torch.Tensor:
    """Rotation matrix of an axis-angle vector: `R = exp(phi^)` (kornia's `So3.exp`).

    Args:
        phi: (..., 3) axis-angle, radians.

    Returns:
        (..., 3, 3) rotation matrices.

    Example:
        >>> so3_exp(torch.tensor([0.0, 0.0, torch.pi / 2])).round(decimals=6) + 0.0
        tensor([[ 0., -1.,  0.],
                [ 1.,  0.,  0.],
                [ 0.,  0.,  1.]])
    """
    _check_last(phi, (3,), "phi")
    return So3.exp(phi).matrix()


def so3_log(R: torch.Tensor) -> torch.Tensor:
    """Axis-angle vector of a rotation matrix, the inverse of `so3_exp` for angles in [0, pi] (kornia's `So3.log`).

    Args:
        R: (..., 3, 3) rotation matrices.

    Returns:
        (..., 3) axis-angle, radians.

    Example:
        >>> phi = torch.tensor([[0.1, -0.2, 0.3], [0.0, 0.0, 0.0]])
        >>> torch.allclose(so3_log(so3_exp(phi)), phi, atol=1e-6)
        True
    """
    _check_last(R, (3, 3), "R")
    return So3.from_matrix(R).log()


def make_pose(R: torch.Tensor, t: torch.Tensor) -> torch.Tensor:
    """Homogeneous matrix from rotation and translation.

    Args:
        R: (..., 3, 3).
        t: (..., 3).

    Returns:
        (..., 4, 4).

    Example:
        >>> make_pose(torch.eye(3), torch.tensor([1.0, 2.0, 3.0]))
        tensor([[1., 0., 0., 1.],
                [0., 1., 0., 2.],
                [0., 0., 1., 3.],
                [0., 0., 0., 1.]])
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

    Example:
        >>> pose_from_vec(torch.tensor([1.0, 0.0, 0.0, 0.0, 0.0, torch.pi])).round(decimals=6) + 0.0
        tensor([[-1.,  0.,  0.,  1.],
                [ 0., -1.,  0.,  0.],
                [ 0.,  0.,  1.,  0.],
                [ 0.,  0.,  0.,  1.]])
    """
    _check_last(v, (6,), "v")
    return make_pose(so3_exp(v[..., 3:]), v[..., :3])


def vec_from_pose(T: torch.Tensor) -> torch.Tensor:
    """Pose vector `(p, phi)` of a pose; inverse of `pose_from_vec`.

    Args:
        T: (..., 4, 4).

    Returns:
        (..., 6).

    Example:
        >>> v = torch.tensor([[0.5, -1.0, 2.0, 0.3, 0.2, -0.1]])
        >>> torch.allclose(vec_from_pose(pose_from_vec(v)), v, atol=1e-6)
        True
    """
    _check_last(T, (4, 4), "T")
    return torch.cat([T[..., :3, 3], so3_log(T[..., :3, :3])], dim=-1)


def se3_exp(xi: torch.Tensor) -> torch.Tensor:
    """Exponential map of se(3): `T = exp(xi^)` with `xi = (rho, omega)`, translation `V(omega) rho`
    (Barfoot, eq. 7.86; kornia's `Se3.exp`).

    Args:
        xi: (..., 6) twist (translation part first).

    Returns:
        (..., 4, 4).

    Example:
        >>> se3_exp(torch.tensor([1.0, 0.0, 0.0, 0.0, 0.0, torch.pi / 2])).round(decimals=4) + 0.0
        tensor([[ 0.0000, -1.0000,  0.0000,  0.6366],
                [ 1.0000,  0.0000,  0.0000,  0.6366],
                [ 0.0000,  0.0000,  1.0000,  0.0000],
                [ 0.0000,  0.0000,  0.0000,  1.0000]])
    """
    _check_last(xi, (6,), "xi")
    with _graph_for(xi):
        return Se3.exp(xi).matrix()


def se3_log(T: torch.Tensor) -> torch.Tensor:
    """Logarithm of SE(3), the inverse of `se3_exp` (kornia's `Se3.log`).

    Args:
        T: (..., 4, 4).

    Returns:
        (..., 6) twist `(rho, omega)`.

    Example:
        >>> xi = torch.tensor([[1.0, 2.0, 3.0, 0.1, 0.2, 0.3]])
        >>> torch.allclose(se3_log(se3_exp(xi)), xi, atol=1e-6)
        True
    """
    _check_last(T, (4, 4), "T")
    with _graph_for(T):
        return Se3.from_matrix(T).log()


def inverse(T: torch.Tensor) -> torch.Tensor:
    """Inverse of rigid transforms, `[R^T, -R^T t]` (the matrix form: kornia's `Se3.inverse`, through quaternions
    and an `nn.Module` a call, makes a demo training step 1.29x as long; module docstring).

    Args:
        T: (..., 4, 4).

    Returns:
        (..., 4, 4).

    Example:
        >>> T = pose_from_vec(torch.tensor([1.0, 2.0, 3.0, 0.0, 0.0, torch.pi / 2]))
        >>> inverse(T).round(decimals=6) + 0.0
        tensor([[ 0.,  1.,  0., -2.],
                [-1.,  0.,  0.,  1.],
                [ 0.,  0.,  1., -3.],
                [ 0.,  0.,  0.,  1.]])
    """
    _check_last(T, (4, 4), "T")
    R_t = T[..., :3, :3].transpose(-1, -2)
    return make_pose(R_t, -(R_t @ T[..., :3, 3:4])[..., 0])


def compose(T_a_b: torch.Tensor, T_b_c: torch.Tensor) -> torch.Tensor:
    """`T_a_c = T_a_b @ T_b_c`, broadcasting leading dimensions (the matrix product, for the reason of `inverse`).

    Args:
        T_a_b: (..., 4, 4).
        T_b_c: (..., 4, 4).

    Returns:
        (..., 4, 4).

    Example:
        >>> T_a_b = pose_from_vec(torch.tensor([1.0, 0.0, 0.0, 0.0, 0.0, torch.pi / 2]))
        >>> T_b_c = pose_from_vec(torch.tensor([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        >>> compose(T_a_b, T_b_c)[:3, 3].round(decimals=6) + 0.0
        tensor([1., 1., 0.])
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

    Example:
        >>> T_w_c = pose_from_vec(torch.tensor([[0.0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 0], [3, 0, 0, 0, 0, 0]]))
        >>> relative_poses(T_w_c)[:, :3, 3]
        tensor([[1., 0., 0.],
                [2., 0., 0.]])
    """
    _check_last(T_w_c, (4, 4), "T_w_c")
    return compose(inverse(T_w_c[..., :-1, :, :]), T_w_c[..., 1:, :, :])


def integrate(T_rel: torch.Tensor, origin: torch.Tensor | None = None) -> torch.Tensor:
    """Absolute poses from consecutive motions: `T_w_0 = origin`, `T_w_{i+1} = T_w_i @ T_{i,i+1}`.

    The inverse of `relative_poses`. A parallel prefix product (Hillis-Steele): log2(N) batched
    compositions instead of N sequential ones.

    Args:
        T_rel: (..., N-1, 4, 4).
        origin: (..., 4, 4) pose of frame 0; identity when None.

    Returns:
        (..., N, 4, 4).

    Example:
        >>> step = pose_from_vec(torch.tensor([1.0, 0.0, 0.0, 0.0, 0.0, 0.0]))
        >>> integrate(step.expand(3, 4, 4))[:, 0, 3]
        tensor([0., 1., 2., 3.])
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
        tail = compose(prefix[..., : n - step, :, :], prefix[..., step:, :, :])
        prefix = torch.cat([head, tail], dim=-3)
        step *= 2
    return torch.cat([origin[..., None, :, :], compose(origin[..., None, :, :], prefix)], dim=-3)


def rotmat_to_quat(R: torch.Tensor, order: str = "xyzw") -> torch.Tensor:
    """Unit quaternion of a rotation matrix, with non-negative scalar part.

    Args:
        R: (..., 3, 3).
        order: "xyzw" or "wxyz".

    Returns:
        (..., 4).

    Example:
        >>> rotmat_to_quat(torch.eye(3))
        tensor([0., 0., 0., 1.])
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

    Example:
        >>> euler_to_rotmat(torch.tensor([0.0, 0.0, torch.pi / 2])).round(decimals=6) + 0.0
        tensor([[ 0., -1.,  0.],
                [ 1.,  0.,  0.],
                [ 0.,  0.,  1.]])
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

    Example:
        >>> rotmat_to_euler(euler_to_rotmat(torch.tensor([0.1, -0.2, 0.3])))
        tensor([ 0.1000, -0.2000,  0.3000])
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
