"""Augmentation: flips mirror the poses exactly (and the scene), reversal inverts them, jitter is per window."""

import math

import numpy as np
import pytest
import torch

from dvo.data import augment
from dvo.data.augment import Augmentation, flip_window, photometric, reverse_window
from dvo.data.images import write_rgb
from dvo.data.sequence import Sequence, SequenceReader
from dvo.data.windows import WindowDataset
from dvo.errors import ConfigError
from dvo.geometry import relative_poses
from dvo.render import Scene, make_sequence, render, to_uint8
from tests.reference import kornia_jitter

SIZE = (24, 40)
S4 = torch.diag(torch.tensor([-1.0, 1.0, 1.0, 1.0], dtype=torch.float64))


def synthetic_batch(tmp_path, seq_len=4, frames=6):
    """Windows of a rendered hand-held sequence, as the DataModules collate them, and the sequence."""
    synth = make_sequence(frames, SIZE, "handheld", seed=2)
    files = []
    for i, frame in enumerate(synth.frames()):
        files.append(tmp_path / f"{i}.png")
        write_rgb(files[-1], frame)
    sequence = Sequence("s", "tum", files, synth.timestamps, synth.poses, synth.intrinsics, SIZE)
    windows = WindowDataset([SequenceReader(sequence)], seq_len)
    batch = torch.utils.data.default_collate([windows[i] for i in range(len(windows))])
    return batch, synth


def mirrored(scene: Scene) -> Scene:
    """The scene mirrored by x -> -x (boxes turn the other way)."""
    centers = scene.centers * torch.tensor([-1.0, 1.0, 1.0])
    return Scene(centers, scene.half_sizes, -scene.yaws, scene.colors, scene.inside, scene.texture_scale, scene.seed)


def test_eval_only_converts(tmp_path):
    batch, _ = synthetic_batch(tmp_path)
    out = Augmentation(flip_p=1.0, reverse_p=1.0)(batch, train=False)
    assert out["images"].dtype == torch.float32 and out["images"].max() <= 1.0
    assert torch.equal(out["images"], batch["images"].float() / 255) and torch.equal(out["poses"], batch["poses"])


def test_flipped_poses_equal_mirrored_ground_truth(tmp_path):
    batch, synth = synthetic_batch(tmp_path)
    out = Augmentation(flip_p=1.0, jitter=False)(batch)
    gt_mirrored = S4 @ torch.from_numpy(synth.poses) @ S4  # the trajectory of the mirrored world
    for b in range(len(out["poses"])):
        window = gt_mirrored[b : b + 4]
        expected = torch.linalg.inv(window[0]) @ window
        assert torch.allclose(out["poses"][b].double(), expected, atol=1e-5)
        assert torch.allclose(out["rel_poses"][b].double(), relative_poses(window), atol=1e-5)
        assert torch.allclose(torch.linalg.det(out["poses"][b, :, :3, :3]), torch.ones(4))
    assert torch.equal(out["images"], batch["images"].flip(-1).float() / 255)


def test_mirrored_scene_renders_as_the_flipped_image():
    synth = make_sequence(3, SIZE, "car", seed=4)
    K = torch.from_numpy(synth.intrinsics)
    K[0, 2] = 0.4 * SIZE[1]  # off-centre principal point: cx -> W-1-cx must be exact
    batch = {"images": torch.stack([torch.from_numpy(to_uint8(render(synth.scene, torch.from_numpy(T), K, SIZE,
                                                                     False).image)) for T in synth.poses])
             .permute(0, 3, 1, 2)[None], "poses": torch.from_numpy(synth.poses)[None],
             "rel_poses": relative_poses(torch.from_numpy(synth.poses))[None], "intrinsics": K[None]}
    flipped = flip_window(batch, torch.tensor([True]))
    scene = mirrored(synth.scene)
    for t in range(3):
        image = render(scene, flipped["poses"][0, t], flipped["intrinsics"][0], SIZE, False).image
        mirror = torch.from_numpy(to_uint8(image)).permute(2, 0, 1)
        differ = (mirror.int() - flipped["images"][0, t].int()).abs().amax(0) > 1
        assert differ.float().mean() < 0.01


def test_reversal_inverts_relative_poses(tmp_path):
    batch, _ = synthetic_batch(tmp_path)
    out = reverse_window(batch, torch.tensor([True, False, True]))
    assert torch.equal(out["images"][0], batch["images"][0].flip(0))
    assert torch.equal(out["images"][1], batch["images"][1])
    assert out["frame_index"][0].tolist() == [3, 2, 1, 0]
    assert torch.allclose(out["poses"][:, 0], torch.eye(4).expand(3, 4, 4), atol=1e-6)
    assert torch.allclose(relative_poses(out["poses"]), out["rel_poses"], atol=1e-5)
    assert torch.allclose(out["rel_poses"][0, 0], torch.linalg.inv(batch["rel_poses"][0, -1]), atol=1e-6)


def test_jitter_same_within_a_window_different_across():
    torch.manual_seed(0)
    images = torch.full((2, 3, 3, 4, 4), 0.5)
    images[:, :, 0] = 0.7
    batch = {"images": images}
    out = Augmentation(flip_p=0.0, reverse_p=0.0)(batch)["images"]
    assert torch.allclose(out[:, 0], out[:, 1]) and torch.allclose(out[:, 0], out[:, 2])
    assert not torch.allclose(out[0], out[1])
    assert np.isfinite(out.numpy()).all() and out.min() >= 0 and out.max() <= 1


def test_photometric_equals_kornias_four_adjustments_in_turn():
    """One pass equals adjust_brightness, adjust_contrast, adjust_saturation, adjust_hue of kornia.enhance, on
    random colours, greys, black and white, saturation clamped at 1 and hue turned across 0 and 2 pi."""
    generator = torch.Generator().manual_seed(0)
    images = torch.rand(8, 3, 6, 7, generator=generator)
    images[0] = images[0].mean(0, keepdim=True)  # grey
    images[1, :, :2] = 0.0  # black
    images[1, :, 2:4] = 1.0  # white
    images[2, 0], images[2, 1] = 1.0, 0.0  # saturated red to magenta, hue near 0 / 2 pi
    brightness = torch.tensor([0.0, 0.1, -0.1, 0.05, -0.05, 0.0, 0.3, -0.3])
    contrast = torch.tensor([1.0, 0.8, 1.2, 0.9, 1.1, 1.0, 0.5, 1.5])
    saturation = torch.tensor([1.0, 1.2, 1.2, 0.8, 0.0, 2.0, 1.1, 0.9])
    hue = torch.tensor([0.0, 0.05, -0.05, 3.0, -3.0, 0.5, -0.01, 0.01])
    expected = kornia_jitter(images, brightness, contrast, saturation, hue)
    out = photometric(images, brightness, contrast, saturation, hue)
    assert torch.allclose(out, expected, atol=1e-5)
    assert out.min() >= 0 and out.max() <= 1


def test_jitter_on_the_cpu_in_chunks_equals_one_pass(monkeypatch):
    """Frames jittered a few at a time (the CPU path) get what the whole batch in one pass gets."""
    images = torch.rand(3, 4, 3, 8, 8, generator=torch.Generator().manual_seed(1))
    out = {}
    for pixels in (5 * 8 * 8, 10**9):  # 12 frames in chunks of 5, 5 and 2; all 12 at once
        monkeypatch.setattr(augment, "CPU_CHUNK_PIXELS", pixels)
        torch.manual_seed(0)
        out[pixels] = Augmentation(flip_p=0.0)({"images": images})["images"]
    assert torch.equal(out[5 * 8 * 8], out[10**9])
    assert not torch.equal(out[10**9][0], out[10**9][1])  # and the windows differ


@pytest.mark.parametrize("name, value", [("contrast", 1.5), ("saturation", -0.1), ("hue", 4.0), ("brightness", -1.0),
                                         ("flip_p", 1.5), ("reverse_p", -0.5)])
def test_jitter_ranges_outside_their_bounds_are_config_errors(name, value):
    with pytest.raises(ConfigError, match=f"augmentation {name} must be in"):
        Augmentation(**{name: value})


def test_gamma_and_noise_are_drawn_per_window_and_stay_in_range() -> None:
    """Gamma moves a window's dark pixels by one factor (the frames of a window alike); the noise differs by
    frame, the frames stay in [0, 1]; both off by default."""
    torch.manual_seed(0)
    images = torch.rand(4, 3, 3, 16, 24)
    plain = Augmentation(flip_p=0.0, brightness=0.0, contrast=0.0, saturation=0.0, hue=0.0)
    batch = {"images": images}
    assert torch.allclose(plain(batch)["images"], images, atol=1e-6)
    gamma = Augmentation(flip_p=0.0, brightness=0.0, contrast=0.0, saturation=0.0, hue=0.0, gamma=0.7)
    out = gamma(batch)["images"]
    exponent = torch.log(out.clamp_min(1e-6)) / torch.log(images.clamp_min(1e-6))
    per_window = exponent[(images > 0.05) & (images < 0.95)].view(-1)
    assert per_window.min() >= math.exp(-0.7) - 1e-3 and per_window.max() <= math.exp(0.7) + 1e-3
    window_0 = exponent[0][(images[0] > 0.05) & (images[0] < 0.95)]
    assert window_0.std() < 1e-3 and exponent.flatten(1).median(1).values.std() > 0.01
    noisy = Augmentation(flip_p=0.0, brightness=0.0, contrast=0.0, saturation=0.0, hue=0.0, noise=0.05)
    flat = {"images": torch.full((2, 3, 3, 16, 24), 0.5)}
    out = noisy(flat)["images"]
    assert out.min() >= 0 and out.max() <= 1 and not torch.equal(out[:, 0], out[:, 1])
