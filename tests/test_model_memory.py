"""Remembering: motion-based selection on hand-made motions, capacity, batched samples."""

import torch

from dvo.geometry import pose_from_vec
from dvo.model.memory import remember, select


def motions(translation: list[float], rotation: list[float]) -> torch.Tensor:
    """(1, len, 4, 4): translation along z (m) and rotation about y (rad) per frame."""
    v = torch.zeros(1, len(translation), 6)
    v[0, :, 2] = torch.tensor(translation)
    v[0, :, 4] = torch.tensor(rotation)
    return pose_from_vec(v)


def test_straight_ahead_stores_every_third_frame() -> None:
    stored = select(motions([0.25] * 10, [0.0] * 10), theta_rot=0.005, theta_trans=0.6)
    assert stored[0].nonzero().flatten().tolist() == [0, 3, 6, 9]


def test_rotation_only() -> None:
    stored = select(motions([0.0] * 9, [0.002] * 9), theta_rot=0.005, theta_trans=0.6)
    assert stored[0].nonzero().flatten().tolist() == [0, 3, 6]


def test_rules_or_and() -> None:
    # translation reaches 0.6 m every 3rd frame, rotation reaches 0.005 rad every 2nd frame.
    motion = motions([0.25] * 8, [0.003] * 8)
    either = select(motion, theta_rot=0.005, theta_trans=0.6, rule="or")
    both = select(motion, theta_rot=0.005, theta_trans=0.6, rule="and")
    assert either[0].nonzero().flatten().tolist() == [0, 2, 4, 6]
    assert both[0].nonzero().flatten().tolist() == [0, 3, 6]


def test_first_state_always_stored_even_without_motion() -> None:
    assert select(motions([0.0] * 5, [0.0] * 5), 0.005, 0.6)[0].tolist() == [True] + [False] * 4


def test_samples_store_different_frames() -> None:
    motion = torch.cat([motions([0.25] * 6, [0.0] * 6), motions([0.7] * 6, [0.0] * 6)])
    stored = select(motion, 0.005, 0.6)
    assert stored.tolist() == [[True, False, False, True, False, False], [True] * 6]
    H = torch.arange(2 * 6, dtype=torch.float32).view(2, 6, 1, 1, 1).expand(2, 6, 2, 1, 1)
    memory = remember(H, stored, capacity=4)
    assert memory.frame.tolist() == [[0, 3, -1, -1], [2, 3, 4, 5]]
    assert memory.valid.tolist() == [[True, True, False, False], [True] * 4]
    assert memory.slots[:, :, 0, 0, 0].tolist() == [[0.0, 3.0, 0.0, 0.0], [8.0, 9.0, 10.0, 11.0]]


def test_capacity_overflow_drops_the_oldest() -> None:
    stored = select(motions([1.0] * 7, [0.0] * 7), 0.005, 0.6)
    assert stored.all()
    H = torch.randn(1, 7, 3, 2, 2, requires_grad=True)
    memory = remember(H, stored, capacity=3)
    assert memory.frame.tolist() == [[4, 5, 6]]
    torch.testing.assert_close(memory.slots[0], H[0, 4:])
    memory.slots.sum().backward()
    assert H.grad[0, :4].abs().sum() == 0 and (H.grad[0, 4:] == 1).all()


def test_thresholds_per_window_equal_one_call_per_window() -> None:
    # The same slow motion (2.5 cm, 2 mrad a frame) under the paper's KITTI and TUM thresholds.
    motion = motions([0.025] * 8, [0.002] * 8).expand(2, -1, -1, -1)
    kitti, tum = (0.005, 0.6), (0.01, 0.01)
    both = select(motion, torch.tensor([kitti[0], tum[0]]), torch.tensor([kitti[1], tum[1]]))
    assert both[0].tolist() == select(motion[:1], *kitti)[0].tolist()
    assert both[1].tolist() == select(motion[:1], *tum)[0].tolist()
    assert both[0].nonzero().flatten().tolist() == [0, 3, 6]  # rotation reaches 5 mrad every 3rd frame
    assert both[1].tolist() == [True] * 8  # 2.5 cm > 1 cm every frame
