"""FlowNetS encoder: layer shapes, FlowNetPytorch checkpoints, our own checkpoints, the flow decoder."""

import pytest
import torch

from dvo.errors import ConfigError
from dvo.model.encoder import FLOWNET_LAYERS, FlowNetEncoder, WeightsError, load_flownet_weights
from dvo.model.flownet import FlowNetS
from dvo.model.network import AdaptiveMemoryVO

TINY = 1 / 16


def flownet_pytorch_state(batch_norm: bool, width: float = 1.0) -> dict[str, torch.Tensor]:
    """A full FlowNetS state dict with FlowNetPytorch's public key names (random values)."""
    state = {}
    c = lambda n: max(1, round(n * width))  # noqa: E731
    for name, c_in, c_out, k, _ in (*FLOWNET_LAYERS, ("conv6_1", 1024, 1024, 3, 1)):
        c_in = c_in if name == "conv1" else c(c_in)
        state[f"{name}.0.weight"] = torch.randn(c(c_out), c_in, k, k) * 0.05
        if batch_norm:
            state[f"{name}.1.weight"] = torch.rand(c(c_out)) + 0.5
            state[f"{name}.1.bias"] = torch.randn(c(c_out))
            state[f"{name}.1.running_mean"] = torch.randn(c(c_out))
            state[f"{name}.1.running_var"] = torch.rand(c(c_out)) + 0.5
            state[f"{name}.1.num_batches_tracked"] = torch.tensor(1000)
        else:
            state[f"{name}.0.bias"] = torch.randn(c(c_out)) * 0.05
    state["deconv5.0.weight"] = torch.randn(c(1024), c(512), 4, 4)
    state["predict_flow6.weight"] = torch.randn(2, c(1024), 3, 3)
    state["upsampled_flow6_to_5.weight"] = torch.randn(2, 2, 4, 4)
    return state


def test_feature_shape_and_layer_geometry() -> None:
    encoder = FlowNetEncoder()
    assert encoder.conv1[0].kernel_size == (7, 7) and encoder.conv1[0].stride == (2, 2)
    assert encoder.conv3[0].padding == (2, 2) and encoder.conv6[0].out_channels == 1024
    assert isinstance(encoder.conv1[1], torch.nn.LeakyReLU) and encoder.conv1[1].negative_slope == 0.1
    tiny = FlowNetEncoder(width=TINY)
    assert tiny(torch.rand(2, 6, 128, 192)).shape == (2, 64, 2, 3)


@pytest.mark.parametrize("batch_norm", [False, True])
def test_loads_flownet_pytorch_checkpoint(tmp_path, batch_norm: bool) -> None:
    torch.manual_seed(0)
    path = tmp_path / "flownets.pth.tar"
    state = flownet_pytorch_state(batch_norm, TINY)
    torch.save({"arch": "flownets", "epoch": 300, "div_flow": 20, "state_dict": state}, path)
    encoder = FlowNetEncoder(width=TINY, batch_norm=batch_norm).eval()
    x = torch.rand(1, 6, 64, 64)
    before = encoder(x)
    load_flownet_weights(encoder, path)
    assert not torch.allclose(before, encoder(x))
    torch.testing.assert_close(encoder.conv4_1[0].weight, state["conv4_1.0.weight"])
    if batch_norm:
        torch.testing.assert_close(encoder.conv2[1].running_var, state["conv2.1.running_var"])


def test_old_bn_checkpoint_without_num_batches_tracked_loads() -> None:
    state = {k: v for k, v in flownet_pytorch_state(True, TINY).items() if "num_batches_tracked" not in k}
    load_flownet_weights(FlowNetEncoder(width=TINY, batch_norm=True), state)


def test_mismatched_checkpoint_lists_missing_and_unexpected_keys() -> None:
    state = flownet_pytorch_state(batch_norm=True, width=TINY)
    with pytest.raises(WeightsError) as err:
        load_flownet_weights(FlowNetEncoder(width=TINY, batch_norm=False), state)
    assert "conv1.0.bias" in err.value.missing and "conv1.1.running_mean" in err.value.unexpected
    assert "missing keys: conv1.0.bias" in str(err.value) and "conv1.1.running_mean" in str(err.value)
    assert isinstance(err.value, ConfigError)
    with pytest.raises(WeightsError, match="wrong shape"):
        load_flownet_weights(FlowNetEncoder(width=2 * TINY), flownet_pytorch_state(False, TINY))


def test_loads_our_lightning_checkpoints(tmp_path) -> None:
    torch.manual_seed(0)
    flownet = FlowNetS(width=TINY)
    path = tmp_path / "chairs.ckpt"
    torch.save({"state_dict": {f"model.{k}": v for k, v in flownet.state_dict().items()}, "epoch": 3}, path)
    encoder = load_flownet_weights(FlowNetEncoder(width=TINY), path)
    torch.testing.assert_close(encoder.conv6[0].weight, flownet.encoder.conv6[0].weight)
    vo = AdaptiveMemoryVO(width=TINY)  # a whole VO checkpoint: only its encoder is read
    encoder = load_flownet_weights(FlowNetEncoder(width=TINY), {f"model.{k}": v for k, v in vo.state_dict().items()})
    torch.testing.assert_close(encoder.conv1[0].bias, vo.encoder.conv1[0].bias)
    vo2 = AdaptiveMemoryVO(width=TINY, encoder_weights=str(path))
    torch.testing.assert_close(vo2.encoder.conv2[0].weight, flownet.encoder.conv2[0].weight)


def test_unreadable_checkpoint(tmp_path) -> None:
    bad = tmp_path / "bad.pth.tar"
    bad.write_text("not a checkpoint")
    with pytest.raises(ConfigError, match=r"bad\.pth\.tar"):
        load_flownet_weights(FlowNetEncoder(width=TINY), bad)


@pytest.mark.parametrize(("H", "W"), [(64, 64), (96, 160)])
def test_flownet_decoder_scales(H: int, W: int) -> None:
    model = FlowNetS(width=TINY)
    flows = model(torch.rand(2, 6, H, W))
    assert [f.shape[-2:] for f in flows] == [(-(-H // 2**s), -(-W // 2**s)) for s in range(2, 7)]
    assert model.flow(torch.rand(1, 6, H, W)).shape == (1, 2, H, W)
    assert {"deconv5.0.weight", "predict_flow2.weight", "upsampled_flow3_to_2.weight", "conv6_1.0.bias"} <= set(
        model.state_dict()
    )


def test_channels_last_and_compiled_encoder_give_the_same_features_and_keys():
    """`use_channels_last` and an in-place `compile` (the trainer options `channels_last`, `compile_encoder`)
    change neither the features (float rounding aside) nor the state dict's keys, so checkpoints load both ways."""
    torch.manual_seed(0)
    encoder = FlowNetEncoder(width=1 / 16).eval()
    pairs = torch.rand(2, 6, 64, 192)
    keys = list(encoder.state_dict())
    with torch.no_grad():
        plain = encoder(pairs)
        encoder.use_channels_last()
        assert encoder.conv2[0].weight.is_contiguous(memory_format=torch.channels_last)
        torch.testing.assert_close(encoder(pairs), plain, rtol=1e-5, atol=1e-6)
        encoder.compile(backend="aot_eager")
        torch.testing.assert_close(encoder(pairs), plain, rtol=1e-5, atol=1e-6)
    assert list(encoder.state_dict()) == keys


def test_local_input_norm_reads_the_texture_of_dark_and_bright_regions_alike() -> None:
    """The same texture at half the exposure reaches conv1 nearly unchanged; a flat image reaches it as zeros."""
    from dvo.model.encoder import LOCAL_GAIN, local_contrast

    torch.manual_seed(0)
    texture = 0.3 + 0.4 * torch.rand(1, 6, 64, 192)
    bright, dark = local_contrast(texture, 4.0), local_contrast(0.5 * texture, 4.0)
    assert torch.allclose(bright, dark, atol=0.05 * LOCAL_GAIN)
    assert bright.std() == pytest.approx(LOCAL_GAIN, rel=0.2)
    assert local_contrast(torch.full((1, 6, 64, 192), 0.3), 4.0).abs().max() < 1e-4
    encoder = FlowNetEncoder(width=0.0625, input_norm="local").eval()
    assert encoder(texture).shape == FlowNetEncoder(width=0.0625).eval()(texture).shape


def test_an_unknown_input_norm_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="input_norm must be one of 'mean', 'local'"):
        FlowNetEncoder(width=0.0625, input_norm="clahe")
