"""SE(3)/SO(3): round trips, references from scipy, gradients at and near zero rotation; the numpy
operations of the evaluation (`dvo.core.poses`) against scipy and the torch ones."""

import doctest
import math

import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from dvo import geometry as G
from dvo.core import poses as P

torch.manual_seed(0)


def random_phi(n: int, max_angle: float = math.pi - 0.01) -> torch.Tensor:
    axis = torch.nn.functional.normalize(torch.randn(n, 3, dtype=torch.float64), dim=-1)
    return axis * torch.rand(n, 1, dtype=torch.float64) * max_angle


def random_poses(*shape: int) -> torch.Tensor:
    n = int(np.prod(shape)) if shape else 1
    T = G.pose_from_vec(torch.cat([torch.randn(n, 3, dtype=torch.float64) * 5, random_phi(n)], -1))
    return T.reshape(*shape, 4, 4)


def test_so3_exp_matches_scipy():
    phi = random_phi(64)
    ref = torch.from_numpy(Rotation.from_rotvec(phi.numpy()).as_matrix())
    torch.testing.assert_close(G.so3_exp(phi), ref, atol=1e-12, rtol=0)


@pytest.mark.parametrize("scale", [0.0, 1e-9, 1e-5, 1e-2, 1.0, math.pi - 1e-6])
def test_so3_log_round_trip_all_angles(scale):
    phi = torch.nn.functional.normalize(torch.randn(32, 3, dtype=torch.float64), dim=-1) * scale
    back = G.so3_log(G.so3_exp(phi))
    if scale > math.pi - 1e-3:  # the axis sign is ambiguous at pi: compare rotations
        torch.testing.assert_close(G.so3_exp(back), G.so3_exp(phi), atol=1e-9, rtol=0)
    else:
        torch.testing.assert_close(back, phi, atol=1e-10, rtol=1e-8)


def test_se3_exp_log_round_trip_and_scipy_translation():
    xi = torch.cat([torch.randn(20, 3, dtype=torch.float64), random_phi(20, 3.0)], -1)
    torch.testing.assert_close(G.se3_log(G.se3_exp(xi)), xi, atol=1e-9, rtol=1e-9)
    # Reference: matrix exponential of the 4x4 twist matrix.
    M = torch.zeros(20, 4, 4, dtype=torch.float64)
    M[:, :3, :3] = G.skew(xi[:, 3:])
    M[:, :3, 3] = xi[:, :3]
    torch.testing.assert_close(G.se3_exp(xi), torch.linalg.matrix_exp(M), atol=1e-10, rtol=0)


def test_pose_vector_round_trip_and_leading_shapes():
    T = random_poses(2, 3, 5)
    v = G.vec_from_pose(T)
    assert v.shape == (2, 3, 5, 6)
    torch.testing.assert_close(G.pose_from_vec(v), T, atol=1e-10, rtol=0)


@pytest.mark.parametrize("fn", [G.so3_exp, lambda w: G.se3_exp(torch.cat([w, w], -1))])
@pytest.mark.parametrize("scale", [0.0, 1e-6, 1e-3 * 0.99, 1e-3 * 1.01, 0.5])
def test_gradcheck_exp_at_and_near_zero(fn, scale):
    w = (torch.tensor([[0.3, -0.5, 0.8]], dtype=torch.float64) * scale).requires_grad_(True)
    assert torch.autograd.gradcheck(fn, (w,))


@pytest.mark.parametrize("scale", [0.0, 1e-6, 0.5])
def test_gradcheck_log_at_and_near_zero(scale):
    phi = torch.tensor([[0.3, -0.5, 0.8]], dtype=torch.float64) * scale
    R = G.so3_exp(phi).requires_grad_(True)
    grad = torch.autograd.grad(G.so3_log(R).sum(), R)[0]
    assert torch.isfinite(grad).all()
    if scale > 0:
        assert torch.autograd.gradcheck(lambda w: G.so3_log(G.so3_exp(w)), (phi.clone().requires_grad_(True),))


def test_float32_gradients_finite_at_identity():
    v = torch.zeros(4, 6, requires_grad=True)
    T = G.pose_from_vec(v)
    ((G.vec_from_pose(T) ** 2).sum() + T.sum()).backward()
    assert torch.isfinite(v.grad).all()


def test_inverse_compose_relative_integrate():
    T = random_poses(3, 7)
    eye = torch.eye(4, dtype=torch.float64).expand(3, 7, 4, 4)
    torch.testing.assert_close(G.compose(G.inverse(T), T), eye, atol=1e-10, rtol=0)
    rel = G.relative_poses(T)
    assert rel.shape == (3, 6, 4, 4)
    torch.testing.assert_close(rel[:, 2], torch.linalg.inv(T[:, 2]) @ T[:, 3], atol=1e-10, rtol=0)
    torch.testing.assert_close(G.integrate(rel, T[:, 0]), T, atol=1e-9, rtol=0)
    torch.testing.assert_close(G.integrate(rel)[:, 0], eye[:, 0])


def test_integrate_long_sequence_matches_sequential_product():
    rel = random_poses(37)
    rel[:, :3, 3] *= 0.1
    seq = [torch.eye(4, dtype=torch.float64)]
    for r in rel:
        seq.append(seq[-1] @ r)
    torch.testing.assert_close(G.integrate(rel), torch.stack(seq), atol=1e-8, rtol=0)


def test_empty_batches():
    assert G.so3_exp(torch.zeros(0, 3)).shape == (0, 3, 3)
    assert G.so3_log(torch.zeros(0, 3, 3)).shape == (0, 3)
    assert G.vec_from_pose(torch.zeros(0, 5, 4, 4)).shape == (0, 5, 6)
    assert G.relative_poses(torch.zeros(0, 5, 4, 4)).shape == (0, 4, 4, 4)
    assert G.integrate(torch.zeros(2, 0, 4, 4)).shape == (2, 1, 4, 4)
    assert G.rotmat_to_quat(torch.zeros(0, 3, 3)).shape == (0, 4)


@pytest.mark.parametrize("order", ["xyzw", "wxyz"])
def test_quaternions_match_scipy(order):
    R = G.so3_exp(random_phi(50))
    q_ref = torch.from_numpy(Rotation.from_matrix(R.numpy()).as_quat())  # x y z w
    q_ref = q_ref * torch.where(q_ref[:, 3:] < 0, -1.0, 1.0).double()
    if order == "wxyz":
        q_ref = q_ref[:, [3, 0, 1, 2]]
    torch.testing.assert_close(G.rotmat_to_quat(R, order), q_ref, atol=1e-10, rtol=0)
    with pytest.raises(ValueError, match="order"):
        G.rotmat_to_quat(R, "zyxw")


def test_numpy_quaternion_to_matrix_matches_scipy():
    R = G.so3_exp(random_phi(50)).numpy()
    q = Rotation.from_matrix(R).as_quat()  # x y z w, as TUM files
    np.testing.assert_allclose(P.quat_to_rotmat(q * 3.0), R, atol=1e-12, rtol=0)


@pytest.mark.parametrize("axes", ["xyz", "zyx", "yxz", "zxy"])
def test_euler_matches_scipy_intrinsic(axes):
    angles = (torch.rand(40, 3, dtype=torch.float64) - 0.5) * torch.tensor([6.0, 3.0, 6.0], dtype=torch.float64)
    ref = torch.from_numpy(Rotation.from_euler(axes.upper(), angles.numpy()).as_matrix())
    torch.testing.assert_close(G.euler_to_rotmat(angles, axes), ref, atol=1e-12, rtol=0)
    torch.testing.assert_close(G.rotmat_to_euler(ref, axes), angles, atol=1e-9, rtol=0)


def test_rotation_angle_and_orthonormality():
    phi = random_phi(10)
    R = G.so3_exp(phi)
    np.testing.assert_allclose(P.rotation_angle(R.numpy()), phi.norm(dim=-1).numpy(), atol=1e-7, rtol=0)
    assert P.orthonormality_error(R.numpy()).max() < 1e-12
    assert P.orthonormality_error(R.numpy() * 1.1).min() > 0.1


@pytest.mark.parametrize("max_angle", [math.pi - 0.01, 1e-4, 1e-9])
def test_numpy_rotation_vector_equals_so3_log(max_angle):
    """The evaluation's numpy logarithm (yaw rates) and the network's differentiable one agree."""
    axes = torch.nn.functional.normalize(torch.randn(20, 3, dtype=torch.float64), dim=-1)
    for rotations in (G.so3_exp(random_phi(200, max_angle)), G.so3_exp(axes * (math.pi - 1e-4))):
        np.testing.assert_allclose(P.rotation_vector(rotations.numpy()), G.so3_log(rotations).numpy(),
                                   atol=1e-9, rtol=0)


def test_docstring_examples():
    """The examples in dvo.geometry's docstrings run and print what they show."""
    result = doctest.testmod(G)
    assert result.attempted >= 15 and result.failed == 0


def test_plain_inputs_give_plain_results():
    """kornia's Se3 makes a plain translation a parameter; no result of a tensor without grad requires grad."""
    T = random_poses(4).float()
    xi = G.se3_log(T)
    for out in (G.se3_exp(xi), xi, G.inverse(T), G.compose(T, T), G.relative_poses(T), G.integrate(T)):
        assert not out.requires_grad
    v = torch.zeros(2, 6, requires_grad=True)
    assert G.inverse(G.pose_from_vec(v)).requires_grad and G.compose(T[:2], G.pose_from_vec(v)).requires_grad
