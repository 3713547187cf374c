"""Exact optical flow of rendered pairs and `dvo synth --flow` (FlyingChairs layout)."""

import math

import numpy as np
import pytest
import torch
import torch.nn.functional as F

from dvo.cli import main
from dvo.data.chairs import ChairsDataset, read_flo
from dvo.data.images import read_rgb
from dvo.geometry import inverse, make_pose
from dvo.render import flow_mask, flow_pair, flow_sequence, optical_flow, render

WARP_SIZE = (128, 384)  # bilinear resampling of the textures is accurate from about this size on
CLI_SIZE = (32, 96)
FOCAL = 50.0
WARP_GAIN = 3  # the exact flow's warping error is at most a third of the zero flow's
DEPTH_ERRORS = (0.9, 1.1)  # depth scales whose flow must warp worse than the exact one


def intrinsics(size: tuple[int, int]) -> torch.Tensor:
    H, W = size
    return torch.tensor([[FOCAL, 0.0, (W - 1) / 2], [0.0, FOCAL, (H - 1) / 2], [0.0, 0.0, 1.0]], dtype=torch.float64)


def warp_error(flow: torch.Tensor, image_1: torch.Tensor, image_2: torch.Tensor, mask: torch.Tensor) -> float:
    """Mean abs difference between image_1 and image_2 sampled at u1 + flow, over `mask`.

    flow: (2, H, W); images: (H, W, 3); mask: (H, W) bool.
    """
    H, W = mask.shape
    v, u = torch.meshgrid(torch.arange(H), torch.arange(W), indexing="ij")
    grid = torch.stack([(u + flow[0]) / (W - 1) * 2 - 1, (v + flow[1]) / (H - 1) * 2 - 1], -1)
    warped = F.grid_sample(image_2.permute(2, 0, 1)[None], grid[None].float(), align_corners=True)[0]
    return (warped.permute(1, 2, 0) - image_1).abs().mean(-1)[mask].mean().item()


@pytest.mark.parametrize(("motion", "gap"), [("car", 1), ("handheld", 3)])
def test_warping_frame_2_with_the_flow_reproduces_frame_1(motion, gap):
    sequence = flow_sequence(0, WARP_SIZE, motion, seed=0, gap=gap)
    K = torch.from_numpy(sequence.intrinsics)
    T_w_1, T_w_2 = (torch.from_numpy(sequence.poses[i]) for i in (0, gap))
    render_1, render_2 = (render(sequence.scene, T, K, WARP_SIZE) for T in (T_w_1, T_w_2))
    T_1_2 = inverse(T_w_1) @ T_w_2
    flow = optical_flow(render_1.depth, K, T_1_2)
    mask = flow_mask(render_1.depth, K, T_1_2, render_2.depth)
    assert flow.shape == (2, *WARP_SIZE) and mask.float().mean() > 0.5
    exact = warp_error(flow, render_1.image, render_2.image, mask)
    zero = warp_error(torch.zeros_like(flow), render_1.image, render_2.image, mask)
    assert exact * WARP_GAIN <= zero
    for scale in DEPTH_ERRORS:  # exact, not merely roughly right: a slightly wrong depth warps worse
        assert exact < warp_error(optical_flow(render_1.depth * scale, K, T_1_2), render_1.image, render_2.image, mask)
    # The nearest pixel of frame 2 sees the same box.
    u2, v2 = (flow + torch.stack(torch.meshgrid(torch.arange(WARP_SIZE[1]), torch.arange(WARP_SIZE[0]),
                                                indexing="xy"))).round().long()
    assert (render_2.box[v2[mask], u2[mask]] == render_1.box[mask]).float().mean() > 0.99


def test_pure_translation_and_rotation_against_hand_computed_flow():
    size = (4, 6)
    K = intrinsics(size)
    cx, cy = K[0, 2].item(), K[1, 2].item()
    depth = torch.tensor([[2.0, 4.0, 8.0, 1.0, 3.0, math.inf]] * size[0])
    sideways = make_pose(torch.eye(3, dtype=torch.float64), torch.tensor([0.5, 0.0, 0.0], dtype=torch.float64))
    flow = optical_flow(depth, K, sideways)
    np.testing.assert_allclose(flow[0, 2], -FOCAL * 0.5 / depth[2].numpy(), rtol=1e-6)  # -f b / Z, 0 for sky
    assert flow[1].abs().max() == 0

    forward = make_pose(torch.eye(3, dtype=torch.float64), torch.tensor([0.0, 0.0, 1.5], dtype=torch.float64))
    flow = optical_flow(depth, K, forward)
    u, v, Z = 4, 0, 3.0  # the point moves away from the principal point by Z / (Z - t_z)
    assert flow[0, v, u].item() == pytest.approx((u - cx) * (Z / (Z - 1.5) - 1), rel=1e-6)
    assert flow[1, v, u].item() == pytest.approx((v - cy) * (Z / (Z - 1.5) - 1), rel=1e-6)
    assert torch.isnan(flow[:, :, 3]).all()  # 1 m away: behind camera 2
    assert not flow_mask(depth, K, forward)[:, 3].any()

    angle = 0.1  # camera 2 turned right about y: everything, sky too, moves left, whatever the depth
    c, s = math.cos(angle), math.sin(angle)
    turn = make_pose(torch.tensor([[c, 0, s], [0, 1, 0], [-s, 0, c]], dtype=torch.float64), torch.zeros(3))
    flow = optical_flow(depth, K, turn)
    for u in range(size[1]):
        x = (u - cx) / FOCAL
        expected_u = cx + FOCAL * math.tan(math.atan(x) - angle) - u
        expected_v = (1 - cy) * (1 / (s * x + c) - 1)
        assert flow[0, 1, u].item() == pytest.approx(expected_u, rel=1e-5)
        assert flow[1, 1, u].item() == pytest.approx(expected_v, rel=1e-5)


def synth(out, *extra: str) -> int:
    return main(["synth", "--flow", "--out", str(out), "--size", "x".join(map(str, CLI_SIZE)), "--seed", "1", *extra])


def test_synth_flow_round_trips_through_chairs_dataset(tmp_path, capsys):
    out = tmp_path / "chairs"
    assert synth(out, "--pairs", "4", "--motion", "handheld", "--gap", "2") == 0
    assert "wrote 4 flow pairs (3 train, 1 val; 0 skipped)" in capsys.readouterr().out
    train, val = ChairsDataset(out, "train"), ChairsDataset(out, "val")
    assert len(train) == 3 and [val[0]["name"]] == ["00004"]
    item = train[0]
    assert item["images"].shape == (2, 3, *CLI_SIZE) and item["images"].dtype == torch.uint8
    assert item["flow"].shape == (2, *CLI_SIZE)
    image_1, image_2, flow = flow_pair(flow_sequence(0, CLI_SIZE, "handheld", seed=1, gap=2), 0, 2)
    np.testing.assert_array_equal(item["flow"].permute(1, 2, 0).numpy(), flow)
    np.testing.assert_array_equal(read_flo(out / "data" / "00001_flow.flo"), flow)
    np.testing.assert_array_equal(item["images"].permute(0, 2, 3, 1).numpy(), np.stack([image_1, image_2]))
    assert np.abs(flow).max() > 0.5


def test_synth_room_objects_furnish_flow_pairs_and_sequences(tmp_path, capsys):
    """`--room-objects` furnishes the hand-held rooms of the flow pairs and of the sequences alike; a street
    scene has no room to furnish."""
    out = tmp_path / "chairs"
    assert synth(out, "--pairs", "1", "--motion", "handheld", "--gap", "2", "--room-objects", "40") == 0
    rooms = {n: flow_sequence(0, CLI_SIZE, "handheld", seed=1, gap=2, room_objects=n) for n in (None, 40)}
    np.testing.assert_array_equal(read_flo(out / "data" / "00001_flow.flo"), flow_pair(rooms[40], 0, 2)[2])
    # the same path through another room: some view of the furniture moves otherwise than the bare room's walls
    assert any(not np.array_equal(*(flow_pair(rooms[n], first, first + 2)[2] for n in rooms))
               for first in range(0, 200, 40))
    first_frames = []
    for name, extra in (("rooms", ["--room-objects", "40"]), ("bare", [])):
        assert main(["synth", "--out", str(tmp_path / name), "--size", "32x96", "--layout", "tum", "--motion",
                     "handheld", "--sequences", "1", "--frames", "2", *extra]) == 0
        (sequence,) = (tmp_path / name).glob("rgbd_dataset_synth_*")
        first_frames.append(read_rgb(sorted((sequence / "rgb").glob("*.png"))[0]))
    assert not np.array_equal(*first_frames)
    capsys.readouterr()
    assert synth(tmp_path / "street", "--pairs", "1", "--room-objects", "40") == 2
    assert "the car motion's scene is not a room" in capsys.readouterr().err


def test_synth_flow_refuses_a_non_empty_out(tmp_path, capsys):
    out = tmp_path / "chairs"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    assert synth(out, "--pairs", "2") == 2
    assert "--out is not empty (--force writes into it" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]

    assert synth(out, "--pairs", "2", "--force") == 0
    assert (out / "notes.txt").read_text() == "mine" and len(ChairsDataset(out, "all")) == 2
    assert synth(out, "--pairs", "1", "--force") == 2  # pair 00002 would stay without a split line
    assert "1 pairs beyond the 1 to write (first 00002_img1.ppm)" in capsys.readouterr().err
    assert synth(out, "--pairs", "1", "--textureless-fraction", "0.5") == 2
    assert "--textureless-fraction applies to sequences" in capsys.readouterr().err
