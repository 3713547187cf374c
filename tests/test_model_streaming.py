"""StreamingVO: same poses as running the windows directly, one encoding per pair, constant memory."""

import pytest
import torch

from dvo.errors import ConfigError
from dvo.model import AdaptiveMemoryVO, StreamingVO

TINY = 1 / 16
H, W = 64, 64


@pytest.fixture(scope="module")
def model() -> AdaptiveMemoryVO:
    torch.manual_seed(0)
    return AdaptiveMemoryVO(width=TINY, theta_trans=0.0).eval()  # stores every state: a busy memory


def windows_directly(model: AdaptiveMemoryVO, frames: torch.Tensor, T: int, stride: int) -> torch.Tensor:
    """The chaining of docs/model.md written out: window at a, anchored at the pose of frame a."""
    n = len(frames)
    poses = [torch.eye(4)] * n
    done = 0
    starts = list(range(0, n - T + 1, stride))
    tail = [n - T] if starts[-1] + T < n else []
    with torch.no_grad():
        for a in starts + tail:
            P = model(frames[a : a + T][None]).abs_poses[0]
            for f in range(max(done, a), a + T):
                poses[f] = poses[a] @ P[f - a]
            done = a + T
    return torch.stack(poses)


@pytest.mark.parametrize(("T", "stride", "n"), [(5, 4, 41), (5, 4, 43), (4, 1, 17), (6, 2, 30)])
def test_streaming_equals_windows(model: AdaptiveMemoryVO, T: int, stride: int, n: int) -> None:
    torch.manual_seed(1)
    frames = torch.rand(n, 3, H, W)
    streamed = StreamingVO(model, window=T, stride=stride).run(frames)
    assert streamed.shape == (n, 4, 4)
    torch.testing.assert_close(streamed, windows_directly(model, frames, T, stride), atol=1e-5, rtol=1e-5)


def test_push_returns_poses_when_a_window_completes(model: AdaptiveMemoryVO) -> None:
    stream = StreamingVO(model, window=4)
    returned = [stream.push(torch.rand(3, H, W)) for _ in range(10)]
    assert [None if r is None else len(r) for r in returned] == [None, None, None, 4, None, None, 3, None, None, 3]
    torch.testing.assert_close(returned[3][0], torch.eye(4))
    assert stream.flush() is None


def test_each_pair_encoded_once(model: AdaptiveMemoryVO) -> None:
    calls = []
    handle = model.encoder.register_forward_hook(lambda m, i, o: calls.append(i[0].shape[0]))
    try:
        StreamingVO(model, window=5, stride=1).run(torch.rand(20, 3, H, W))
    finally:
        handle.remove()
    assert sum(calls) == 19


def test_memory_does_not_grow_over_a_long_stream(model: AdaptiveMemoryVO) -> None:
    stream = StreamingVO(model, window=5)
    sizes = {}
    for i in range(1, 301):
        stream.push(torch.rand(3, H, W))
        if i in (10, 300):
            sizes[i] = stream.cache_nbytes
    assert sizes[10] == sizes[300] > 0


def test_short_streams(model: AdaptiveMemoryVO) -> None:
    stream = StreamingVO(model, window=11)
    torch.testing.assert_close(stream.run(torch.rand(1, 3, H, W)), torch.eye(4)[None])
    frames = torch.rand(3, 3, H, W)
    with torch.no_grad():
        torch.testing.assert_close(stream.run(frames), model(frames[None]).abs_poses[0], atol=1e-5, rtol=1e-5)


def test_bad_window(model: AdaptiveMemoryVO) -> None:
    with pytest.raises(ConfigError):
        StreamingVO(model, window=5, stride=5)


def test_bf16_mixed_streams_float32_poses_near_float32(model: AdaptiveMemoryVO) -> None:
    """Under `torch.autocast(bfloat16)` (`dvo test --trainer.precision bf16-mixed`) the chained poses stay float32
    and within bfloat16's rounding of the float32 stream."""
    torch.manual_seed(2)
    frames = torch.rand(17, 3, H, W)
    reference = StreamingVO(model, window=5, stride=4).run(frames)
    with torch.autocast("cpu", dtype=torch.bfloat16):
        mixed = StreamingVO(model, window=5, stride=4).run(frames)
    assert mixed.dtype == torch.float32
    assert torch.allclose(mixed, reference, atol=0.05)
