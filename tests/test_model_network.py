"""AdaptiveMemoryVO: shapes, gradients, ablations against the full path with forced attention."""

import pytest
import torch

from dvo.errors import ConfigError
from dvo.geometry import integrate, pose_from_vec
from dvo.lit.vo_module import VOModule
from dvo.model import AdaptiveMemoryVO, Mode
from dvo.model import network as network_module
from dvo.model import refining as refining_module
from dvo.model.tracking import SE3Head

TINY = 1 / 16


def motion_straight(B: int, steps: int, metres: float) -> torch.Tensor:
    v = torch.zeros(B, steps, 6)
    v[..., 2] = metres
    return pose_from_vec(v)


@pytest.mark.parametrize("mode", [m.value for m in Mode])
@pytest.mark.parametrize(("T", "H", "W"), [(2, 64, 64), (5, 64, 128), (7, 96, 64)])
def test_shapes(mode: str, T: int, H: int, W: int) -> None:
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(mode=mode, width=TINY, memory_size=4)
    out = model(torch.rand(2, T, 3, H, W), motion_straight(2, T - 1, 0.7))
    assert out.rel_vec.shape == out.abs_vec.shape == (2, T - 1, 6)
    assert out.rel_poses.shape == (2, T - 1, 4, 4)
    assert out.abs_poses.shape == (2, T, 4, 4)
    torch.testing.assert_close(out.abs_poses[:, 0], torch.eye(4).expand(2, 4, 4))
    if mode == "tracking":
        assert out.alpha is None and out.beta is None and out.stored is None
        torch.testing.assert_close(out.abs_poses, integrate(out.rel_poses))
    else:
        C = model.encoder.out_channels
        assert out.alpha.shape == (2, T - 1, 4) and out.beta.shape == (2, T - 1, 4, C)
        assert out.stored.shape == (2, T - 1) and out.stored.all()  # 0.7 m per frame > theta_trans
        torch.testing.assert_close(out.alpha.sum(-1), torch.ones(2, T - 1))
        empty = out.slot_frame < 0
        assert empty.sum() == 2 * max(0, 4 - (T - 1))
        assert (out.alpha * empty[:, None]).abs().sum() == 0


@pytest.mark.parametrize("similarity", ["cosine", "centred"])
def test_gradients_reach_every_parameter_in_full_mode(similarity: str) -> None:
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(mode="full", width=TINY, batch_norm=True, attention_temperature=0.2,
                             learn_temperature=True, attention_similarity=similarity)
    out = model(torch.rand(2, 5, 3, 64, 64), motion_straight(2, 4, 0.7))
    (out.rel_vec.sum() + out.abs_vec.sum()).backward()
    silent = [n for n, p in model.named_parameters() if p.grad is None or not p.grad.abs().sum() > 0]
    assert not silent


def _pair(mode: str) -> tuple[AdaptiveMemoryVO, AdaptiveMemoryVO]:
    torch.manual_seed(0)
    full = AdaptiveMemoryVO(mode="full", width=TINY)
    ablated = AdaptiveMemoryVO(mode=mode, width=TINY)
    ablated.load_state_dict(full.state_dict())
    return full.eval(), ablated.eval()


def test_no_temporal_is_full_path_with_uniform_alpha(monkeypatch: pytest.MonkeyPatch) -> None:
    full, ablated = _pair("no_temporal")
    images, motion = torch.rand(1, 7, 3, 64, 64), motion_straight(1, 6, 0.3)
    reference = full(images, motion)
    monkeypatch.setattr(
        refining_module, "temporal_attention",
        lambda G, slots, valid, tau, similarity: refining_module.uniform_attention(valid),
    )
    forced, out = full(images, motion), ablated(images, motion)
    torch.testing.assert_close(out.abs_vec, forced.abs_vec)
    torch.testing.assert_close(out.alpha, forced.alpha)
    assert not torch.allclose(out.abs_vec, reference.abs_vec)  # the attention does matter
    filled = out.stored.sum(-1, keepdim=True).float()
    torch.testing.assert_close(out.alpha.sum(-1), torch.ones(1, 6))
    torch.testing.assert_close(out.alpha.max(-1).values, (1 / filled).expand(1, 6))


def test_no_spatial_is_full_path_with_unit_beta(monkeypatch: pytest.MonkeyPatch) -> None:
    full, ablated = _pair("no_spatial")
    images, motion = torch.rand(1, 7, 3, 64, 64), motion_straight(1, 6, 0.3)
    reference = full(images, motion)
    monkeypatch.setattr(refining_module, "spatial_attention", lambda G, slots, norm: slots.new_ones(slots.shape[:3]))
    forced, out = full(images, motion), ablated(images, motion)
    torch.testing.assert_close(out.abs_vec, forced.abs_vec)
    assert (out.beta == 1).all()
    assert not torch.allclose(out.abs_vec, reference.abs_vec)


@pytest.mark.parametrize("beta_norm", ["softmax", "sigmoid", "cosine"])
@pytest.mark.parametrize("first_guidance", ["tracking", "zeros"])
def test_refining_options(beta_norm: str, first_guidance: str) -> None:
    model = AdaptiveMemoryVO(width=TINY, beta_norm=beta_norm, first_guidance=first_guidance)
    out = model(torch.rand(1, 4, 3, 64, 64), motion_straight(1, 3, 0.7))
    assert torch.isfinite(out.abs_vec).all()
    if beta_norm == "softmax":
        torch.testing.assert_close(out.beta.mean(-1), torch.ones(out.beta.shape[:3]))  # weights average 1
    if first_guidance == "zeros":  # step 1: zero similarities, uniform alpha over the filled slots
        torch.testing.assert_close(out.alpha[:, 0, :3], torch.full((1, 3), 1 / 3))


def test_memory_motion_pred_ignores_given_motion() -> None:
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(width=TINY, memory_motion="pred", theta_rot=0.5).eval()
    images = torch.rand(1, 5, 3, 64, 64)
    torch.testing.assert_close(model(images, motion_straight(1, 4, 5.0)).abs_vec, model(images).abs_vec)
    assert model(images).stored.tolist() == [[True, False, False, False]]  # untrained predictions: small motions


@pytest.mark.parametrize(
    "kwargs", [{"mode": "bogus"}, {"memory_rule": "xor"}, {"memory_motion": "x"}, {"width": 0}, {"beta_norm": "x"},
               {"head_grid": [2]}, {"head_grid": [0, 3]}, {"attention_similarity": "dot"}]
)
def test_bad_options(kwargs: dict) -> None:
    with pytest.raises(ConfigError):
        AdaptiveMemoryVO(**kwargs)


@pytest.mark.parametrize("head_grid", [None, [2, 3]])
def test_se3_head_sees_where_a_feature_is_only_with_a_grid(head_grid: list[int] | None) -> None:
    """The same feature at two interior places of the map: global pooling gives one pose, a grid two."""
    torch.manual_seed(0)
    head = SE3Head(4, 8, "none", None if head_grid is None else tuple(head_grid)).eval()
    left, right = torch.zeros(2, 1, 4, 8, 12)
    left[..., 3, 3], right[..., 3, 8] = 1.0, 1.0
    moved = (head(left) - head(right)).abs().max() / head(left).abs().max()
    if head_grid is None:
        assert moved < 1e-5
    else:
        assert moved > 0.05


def test_head_grid_works_at_any_image_size_and_is_the_flattened_map_at_its_size() -> None:
    torch.manual_seed(0)
    model = AdaptiveMemoryVO(mode="full", width=TINY, memory_size=3, batch_norm=True, head_norm="batch",
                             head_grid=[2, 3]).eval()
    for H, W in ((64, 64), (128, 192), (256, 384)):
        assert model(torch.rand(1, 3, 3, H, W)).abs_vec.shape == (1, 2, 6)
    head, O = model.tracking.se3, torch.rand(2, model.encoder.out_channels, 2, 3)
    flat = head.batch_norm(head.conv(O).flatten(1))
    torch.testing.assert_close(head(O), head.fc(flat))


def test_rejects_single_frame() -> None:
    with pytest.raises(ValueError, match="T >= 2"):
        AdaptiveMemoryVO(width=TINY)(torch.rand(1, 1, 3, 64, 64))


def test_memory_thresholds_per_dataset_in_training_and_evaluation(monkeypatch: pytest.MonkeyPatch) -> None:
    seen = []
    real_select = network_module.select
    def recording_select(motion, theta_rot, theta_trans, rule):
        seen.append((theta_rot, theta_trans))
        return real_select(motion, theta_rot, theta_trans, rule)

    monkeypatch.setattr(network_module, "select", recording_select)
    module = VOModule(AdaptiveMemoryVO(width=1 / 16, theta_rot=0.005, theta_trans=0.6),
                      memory_thresholds={"tum": [0.01, 0.01]})
    T = 4
    images = torch.randint(0, 256, (2, T, 3, 64, 64), dtype=torch.uint8).float() / 255
    poses = torch.eye(4).repeat(2, T, 1, 1)
    module.model_step({"images": images, "poses": poses, "rel_poses": poses[:, 1:], "dataset": ["kitti", "tum"]})
    rot, trans = seen[-1]
    assert rot.tolist() == pytest.approx([0.005, 0.01]) and trans.tolist() == pytest.approx([0.6, 0.01])
    module.predict_sequence(images[0], seq_len=T, dataset="tum")
    assert seen[-1] == (0.01, 0.01)
    module.predict_sequence(images[0], seq_len=T, dataset="kitti")  # not named: the network's own
    assert seen[-1] == (0.005, 0.6)
    with pytest.raises(ConfigError, match=r"memory_thresholds\['tum'\]"):
        VOModule(AdaptiveMemoryVO(width=1 / 16), memory_thresholds={"tum": [0.01]})
