"""Attention pictures and salience maps on a freshly initialised tiny network."""

import math
from pathlib import Path

import numpy as np
import pytest
import torch

from dvo.attention import AttentionRecord, AttentionRecorder, salience, write_pictures
from dvo.errors import ConfigError, DataError
from dvo.model import AdaptiveMemoryVO, StreamingVO

T, H, W = 5, 64, 64


@pytest.fixture(scope="module")
def network() -> AdaptiveMemoryVO:
    torch.manual_seed(0)
    return AdaptiveMemoryVO(width=1 / 16, memory_size=4, theta_trans=0.0).eval()


@pytest.fixture(scope="module")
def frames() -> torch.Tensor:
    torch.manual_seed(1)
    return torch.rand(14, 3, H, W)


@pytest.fixture(scope="module")
def record(network: AdaptiveMemoryVO, frames: torch.Tensor) -> AttentionRecord:
    recorder = AttentionRecorder(len(frames))
    StreamingVO(network, window=T, on_window=recorder).run(frames)
    return recorder.record


def test_record_maps_slots_to_sequence_frames(record: AttentionRecord) -> None:
    assert record.alpha.shape == (14, 4) and record.beta.shape == (14, 4, 64) and record.slot_frame.shape == (14, 4)
    assert np.isnan(record.alpha[0]).all() and (record.slot_frame[0] == -1).all()
    # frame 5 is refined by the window over frames 4..8 (stride 4): its slots hold frames of that window
    held = record.slot_frame[5][record.slot_frame[5] >= 0]
    assert set(held) <= set(range(5, 9)) and len(held) > 0
    np.testing.assert_allclose(np.nansum(record.alpha[1:], axis=1), 1, atol=1e-5)


def test_record_round_trips_through_npz(record: AttentionRecord, tmp_path: Path) -> None:
    loaded = AttentionRecord.load(record.save(tmp_path / "a.npz"))
    np.testing.assert_array_equal(loaded.slot_frame, record.slot_frame)
    np.testing.assert_array_equal(loaded.beta, record.beta)
    np.savez(tmp_path / "bad.npz", alpha=record.alpha)
    with pytest.raises(DataError, match="lacks"):
        AttentionRecord.load(tmp_path / "bad.npz")


def test_tracking_mode_has_no_attention(frames: torch.Tensor) -> None:
    recorder = AttentionRecorder(len(frames))
    with pytest.raises(ConfigError, match="tracking"):
        StreamingVO(AdaptiveMemoryVO(mode="tracking", width=1 / 16), window=T, on_window=recorder).run(frames)


def test_salience_reaches_past_and_future_frames(network: AdaptiveMemoryVO, frames: torch.Tensor) -> None:
    maps = salience(network, frames[:T], step=2)
    assert maps.shape == (T, H, W) and (maps >= 0).all()
    # the pose of frame 2 draws on every frame of the window through the memory (the paper's Fig. 7)
    assert all(float(maps[i].sum()) > 0 for i in range(T))
    with pytest.raises(ConfigError, match="step"):
        salience(network, frames[:T], step=T)


def test_pictures_are_written(network: AdaptiveMemoryVO, frames: torch.Tensor, record: AttentionRecord,
                              tmp_path: Path) -> None:
    paths = write_pictures(tmp_path, record, network, frames[:T], prefix="x-")
    assert sorted(paths) == ["channel", "salience", "temporal"]
    assert all(p.is_file() and p.stat().st_size > 1000 and p.name.startswith("x-") for p in paths.values())


def test_temperature_sharpens_alpha() -> None:
    from dvo.model.refining import Refining, attention_entropy, temporal_attention

    torch.manual_seed(0)
    G, slots = torch.randn(2, 4, 1, 3), torch.randn(2, 5, 4, 1, 3)
    valid = torch.tensor([[True] * 5, [True, True, False, False, False]])
    paper, sharp = temporal_attention(G, slots, valid), temporal_attention(G, slots, valid, 0.05)
    ratio = paper[0].max() / paper[0].min()
    assert ratio <= math.e ** 2 + 1e-4  # the paper's form: at most e^2 between two slots
    assert sharp[0].max() / sharp[0].min() > 1e3 and (sharp[1, 2:] == 0).all()
    entropy, uniform = attention_entropy(paper)
    assert torch.allclose(uniform, torch.log(torch.tensor([5.0, 2.0])))
    assert (entropy <= uniform + 1e-6).all() and (attention_entropy(sharp)[0] < entropy).all()
    assert "temperature.log_tau" not in Refining(4, 8).state_dict()
    learned = Refining(4, 8, temperature=0.5, learn_temperature=True)
    assert learned.temperature().item() == pytest.approx(0.5)
    with pytest.raises(ConfigError, match="attention_temperature must be > 0"):
        Refining(4, 8, temperature=0.0)


def test_centred_similarity_selects_among_nearly_parallel_slots() -> None:
    """Slots that share one large direction: the paper's cosine sees them alike, the centred one tells them apart."""
    from dvo.model.refining import AttentionSimilarity, attention_entropy, temporal_attention

    torch.manual_seed(0)
    common = 20 * torch.randn(1, 1, 4, 1, 3)
    slots = common + torch.randn(1, 5, 4, 1, 3)
    valid = torch.tensor([[True, True, True, True, False]])
    G = slots[:, 2] + 0.1 * torch.randn(1, 4, 1, 3)  # nearest to slot 2
    paper = temporal_attention(G, slots, valid, 0.1)
    centred = temporal_attention(G, slots, valid, 0.1, AttentionSimilarity.CENTRED)
    uniform = attention_entropy(paper)[1]
    assert attention_entropy(paper)[0] > 0.95 * uniform  # nearly uniform even at tau = 0.1
    assert centred.argmax().item() == 2 and centred[0, 2] > 0.9 and centred[0, 4] == 0
    one = temporal_attention(G, slots, torch.tensor([[True, False, False, False, False]]), 0.1,
                             AttentionSimilarity.CENTRED)
    assert torch.equal(one, torch.tensor([[1.0, 0, 0, 0, 0]]))  # a lone slot: weight 1, no NaN
