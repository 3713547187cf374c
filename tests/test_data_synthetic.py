"""Synthetic generator: exact geometry through the written files, determinism, the CLI and both layouts."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import cv2
import numpy as np
import pytest
import torch
from matplotlib.path import Path as Polygon

from dvo.cli import main as dvo
from dvo.core.motion import frame_motion
from dvo.data import kitti, tum
from dvo.data.images import read_rgb
from dvo.errors import ConfigError
from dvo.render import (
    MOTIONS,
    Scene,
    SyntheticSequence,
    car_motion,
    default_intrinsics,
    make_sequence,
    render,
    write_kitti_sequence,
)
from tests.reference import nearest_boxes

SIZE = (60, 96)
RED = (1.0, 0.0, 0.0)


def box_scene() -> Scene:
    """Grey ground (y = 1.65, y down) and one red box 20 m ahead, turned 0.4 rad."""
    return Scene(centers=torch.tensor([[0.0, 2.15, 0.0], [1.5, 0.9, 20.0]]),
                 half_sizes=torch.tensor([[500.0, 0.5, 500.0], [2.0, 0.75, 2.5]]),
                 yaws=torch.tensor([0.0, 0.4]), colors=torch.tensor([[0.5, 0.5, 0.5], RED]),
                 inside=torch.tensor([False, False]))


def corners(scene: Scene, k: int) -> np.ndarray:
    """(8, 3) world corners of box k."""
    signs = torch.tensor([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=torch.float32)
    return (scene.centers[k] + (signs * scene.half_sizes[k]) @ scene.rotations()[k].T).double().numpy()


def test_box_reprojects_where_poses_and_intrinsics_say(tmp_path):
    scene = box_scene()
    poses, times = car_motion(4, np.random.default_rng(3))
    sequence = SyntheticSequence(scene, poses, times, default_intrinsics(SIZE, 0.6), SIZE, np.zeros(4, bool))
    write_kitti_sequence(tmp_path, "00", sequence)
    read = kitti.read_sequence(tmp_path, "00")  # poses and intrinsics as a user reads them from the files
    v, u = np.mgrid[: SIZE[0], : SIZE[1]]
    pixels = np.stack([u.ravel(), v.ravel()], -1)
    for i in range(len(read)):
        X_c = (np.linalg.inv(read.poses[i]) @ np.c_[corners(scene, 1), np.ones(8)].T)[:3]
        uv = (read.intrinsics @ X_c)[:2] / X_c[2]
        hull = Polygon(cv2.convexHull(uv.T.astype(np.float32))[:, 0])
        expected = hull.contains_points(pixels).reshape(SIZE)
        image = read_rgb(read.frames[i])
        seen = (image[..., 0] > 0) & (image[..., 1] == 0) & (image[..., 2] == 0)
        assert expected.sum() > 50
        assert (seen != expected).sum() <= 2  # only pixel centres within float error of the silhouette


def test_depth_matches_the_hit_point():
    scene = box_scene()
    K = torch.from_numpy(default_intrinsics(SIZE, 0.6))
    out = render(scene, torch.eye(4, dtype=torch.float64), K, SIZE)
    v, u = 59, 3  # a ground pixel below the horizon: depth from the plane equation y = 1.65
    assert out.box[v, u] == 0
    ray = torch.linalg.inv(K) @ torch.tensor([u, v, 1.0], dtype=torch.float64)
    assert out.depth[v, u].item() == pytest.approx(1.65 / ray[1].item(), rel=1e-5)


@pytest.mark.parametrize(("motion", "room_objects", "size"), [("handheld", 48, (48, 72)), ("handheld", 14, (40, 60)),
                                                           ("car", None, (32, 96))])
def test_culled_ray_casting_finds_the_brute_force_nearest_hits(motion, room_objects, size):
    """`render` tests each box on the pixels its projection covers only; every pixel still sees the box, and the
    depth, that testing every box on every ray finds (furniture at the camera included: a path through the room)."""
    sequence = make_sequence(60, size, motion, 7, room_objects=room_objects)
    K = torch.from_numpy(sequence.intrinsics)
    for T in sequence.poses[::6]:
        out = render(sequence.scene, torch.from_numpy(T), K, size)
        box, depth = nearest_boxes(sequence.scene, torch.from_numpy(T), K, size)
        assert torch.equal(out.box, box)
        torch.testing.assert_close(out.depth, depth, rtol=1e-5, atol=1e-6)


def test_deterministic_and_textureless_stretch():
    a = make_sequence(20, (16, 32), "handheld", seed=5, textureless_fraction=0.25)
    b = make_sequence(20, (16, 32), "handheld", seed=5, textureless_fraction=0.25)
    np.testing.assert_array_equal(a.poses, b.poses)
    assert (~a.textured).sum() == 5
    frames_a, frames_b = list(a.frames()), list(b.frames())
    assert all(np.array_equal(x, y) for x, y in zip(frames_a, frames_b, strict=True))
    assert not np.array_equal(make_sequence(20, (16, 32), "handheld", seed=6).poses, a.poses)


def test_car_motion_is_kitti_like():
    poses, times = car_motion(600, np.random.default_rng(0))
    speed = np.linalg.norm(np.diff(poses[:, :3, 3], axis=0), axis=-1) / np.diff(times)
    assert speed.max() <= 25.0 + 1e-9 and speed.max() > 10
    assert np.allclose(np.diff(times), 0.1) and np.allclose(poses[0], np.eye(4))
    assert np.abs(poses[:, 1, 3]).max() < 1e-9  # the camera stays at its height (y down)


def test_quick_hand_held_motions_turn_at_fr1_rpy_pace():
    """`handheld-quick` and `handheld-turns` draw their sequences about twice as quick as `handheld-varied`
    (median yaw per frame), with fr1/rpy's 2.1 degrees per frame inside the spread of their sequences;
    `handheld-turns` translates no faster than `handheld-varied`, `handheld-quick` faster."""
    def motion(name):  # (median yaw deg per frame, max of the sequences', median speed m per frame) of 20 draws
        steps = [frame_motion(MOTIONS[name][0](300, np.random.default_rng(s))[0]) for s in range(20)]
        yaw = [np.degrees(np.abs(angle)).mean() for _, angle in steps]
        return np.median(yaw), min(yaw), max(yaw), np.median([speed.mean() for speed, _ in steps])

    varied, quick, turns = motion("handheld-varied"), motion("handheld-quick"), motion("handheld-turns")
    for drawn in (quick, turns):
        assert drawn[0] > 1.7 * varied[0] and drawn[1] < 2.1 < drawn[2]
    assert varied[2] < 2.1
    assert turns[3] < varied[3] < quick[3]


@pytest.mark.parametrize(("layout", "motion"), [("kitti", "car"), ("tum", "handheld")])
def test_cli_writes_the_real_layouts(tmp_path, layout, motion):
    argv = ["--out", str(tmp_path), "--layout", layout, "--sequences", "2", "--frames", "6", "--size", "16x32",
            "--seed", "1", "--motion", motion]
    assert dvo(["synth", *argv]) == 0
    if layout == "kitti":
        sequence = kitti.read_sequence(tmp_path, "01")
        assert (tmp_path / "sequences" / "01" / "image_2" / "000005.png").is_file()
        assert kitti.read_calib(tmp_path / "sequences" / "01" / "calib.txt").keys() == {"P0", "P1", "P2", "P3", "Tr"}
    else:
        sequence = tum.read_sequence(tmp_path / "rgbd_dataset_synth_01", missing_gt="error")
    assert len(sequence) == 6 and sequence.native_size == (16, 32)
    expected = make_sequence(6, (16, 32), motion, seed=1001)
    T0 = np.linalg.inv(sequence.poses[0])
    np.testing.assert_allclose(T0 @ sequence.poses, np.linalg.inv(expected.poses[0]) @ expected.poses, atol=1e-9)


def test_cli_rejects_bad_options(tmp_path):
    with pytest.raises(SystemExit):
        dvo(["synth", "--out", str(tmp_path), "--size", "16by32"])
    with pytest.raises(SystemExit):
        dvo(["synth", "--out", str(tmp_path), "--textureless-fraction", "1.5"])


def test_parallel_rendering_writes_the_same_files(tmp_path) -> None:
    from dvo.render import generate

    for workers in (1, 2):
        generate(tmp_path / f"w{workers}", "kitti", 2, 4, (16, 48), 3, "car", workers=workers)
    files = sorted(p.relative_to(tmp_path / "w1") for p in (tmp_path / "w1").rglob("*") if p.is_file())
    assert len(files) > 8
    for name in files:
        assert (tmp_path / "w1" / name).read_bytes() == (tmp_path / "w2" / name).read_bytes(), name


def _processes_with(marker: str) -> list[int]:
    """The pids of the processes whose environment holds `marker` (Linux's /proc)."""
    pids = []
    for environ in Path("/proc").glob("[0-9]*/environ"):
        try:
            if marker.encode() in environ.read_bytes():
                pids.append(int(environ.parent.name))
        except OSError:  # ended meanwhile, or not ours to read
            continue
    return pids


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the render workers end with their parent on Linux")
def test_render_workers_end_with_a_killed_render(tmp_path) -> None:
    """A render killed (SIGKILL: no clean-up at all) while its two workers render leaves no worker behind;
    before, they waited for jobs forever (a `dvo fit` stopped while it rendered its data left them so)."""
    marker = f"DVO_TEST_RENDER={tmp_path.name}"
    env = {**os.environ, "DVO_TEST_RENDER": tmp_path.name}
    out = tmp_path / "rooms"
    render = (f"from dvo.render import generate; generate({str(out)!r}, 'tum', 4, 400, (64, 96), 0, "
              "'handheld', workers=2)")
    proc = subprocess.Popen([sys.executable, "-c", render], env=env, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while len(_processes_with(marker)) < 3:  # dvo synth and its two workers
        assert proc.poll() is None and time.monotonic() < deadline, "the workers did not start"
        time.sleep(0.2)
    proc.kill()
    proc.wait()
    deadline = time.monotonic() + 30
    try:
        while left := _processes_with(marker):
            assert time.monotonic() < deadline, f"render workers left running: {left}"
            time.sleep(0.2)
    finally:
        for pid in _processes_with(marker):
            os.kill(pid, signal.SIGKILL)


def test_synth_refuses_a_dataset_root_that_holds_data(shared_data, tmp_path, capsys) -> None:
    """`dvo synth --out` at a KITTI root with real poses: a one-line error, the poses untouched."""
    import shutil

    from dvo.cli import main

    root = tmp_path / "kitti"
    (root / "poses").mkdir(parents=True)
    shutil.copy(shared_data / "trajectories" / "kitti_gt" / "00.txt", root / "poses" / "00.txt")
    before = (root / "poses" / "00.txt").read_bytes()
    args = ["synth", "--out", str(root), "--sequences", "1", "--frames", "3", "--size", "16x48"]
    assert main(args) == 2
    assert "--out is not empty" in capsys.readouterr().err
    assert (root / "poses" / "00.txt").read_bytes() == before
    (tmp_path / "file").write_text("x")
    assert main([*args[:2], str(tmp_path / "file"), *args[3:]]) == 2
    assert "is a file" in capsys.readouterr().err
    assert main([*args, "--force"]) == 0  # asked for: it writes its own files


def test_rooms_take_more_furniture_on_the_same_camera_path(tmp_path) -> None:
    """`room_objects` furnishes the hand-held rooms (the poses are drawn before the scene, so the path stays);
    it is refused for the street scene and below 0, and names the rendered dataset's folder."""
    from dvo.data.datamodules import SyntheticDataModule, SyntheticFlowDataModule

    plain, furnished = (make_sequence(4, (8, 16), "handheld", 7, room_objects=n) for n in (None, 40))
    np.testing.assert_array_equal(plain.poses, furnished.poses)
    assert len(furnished.scene.centers) > len(plain.scene.centers) == 15  # the room and its 14 boxes
    with pytest.raises(ConfigError, match="scene is not a room"):
        make_sequence(4, (8, 16), "car", 7, room_objects=20)
    with pytest.raises(ConfigError, match=">= 0"):
        make_sequence(4, (8, 16), "handheld", 7, room_objects=-1)
    names = [SyntheticDataModule(str(tmp_path), "tum", "handheld", room_objects=n).folder.name for n in (None, 40)]
    assert names == ["tum-handheld-4x300-64x192-seed0-tl0", "tum-handheld-4x300-64x192-seed0-tl0-obj40"]
    flows = [Path(SyntheticFlowDataModule(str(tmp_path), motion="handheld", room_objects=n).root).name
             for n in (None, 40)]
    assert flows == ["flow-handheld-1000-64x192-seed100-gap1", "flow-handheld-1000-64x192-seed100-gap1-obj40"]


def test_render_step_writes_the_frames_a_frame_step_reads(tmp_path) -> None:
    """`render_step` k writes frames 0, k, 2k, ... of the same rooms and paths: read back, they are what
    `frame_step` k reads from the full footage (files, stamps, poses); the datamodule names its folder."""
    import json

    from dvo.data.datamodules import SyntheticDataModule, every
    from dvo.render import jobs

    jobs.generate(tmp_path / "full", "tum", 1, 10, (16, 24), 5, "handheld", workers=1, room_objects=6)
    jobs.generate(tmp_path / "every3", "tum", 1, 10, (16, 24), 5, "handheld", workers=1, room_objects=6,
                       render_step=3)
    full, stepped = (tum.read_sequence(tmp_path / name / "rgbd_dataset_synth_00", "error")
                     for name in ("full", "every3"))
    read = every(full, 3)
    assert len(stepped) == len(read) == 4
    np.testing.assert_array_equal(stepped.timestamps, read.timestamps)
    np.testing.assert_allclose(stepped.poses, read.poses, atol=1e-9)
    assert [f.read_bytes() for f in stepped.frames] == [f.read_bytes() for f in read.frames]
    with pytest.raises(ConfigError, match="render_step"):
        make_sequence(4, (8, 16), "handheld", 7, render_step=0)
    module = SyntheticDataModule(str(tmp_path), "tum", "handheld", room_objects=48, render_step=3, test_count=2)
    assert {prefix: folder.name for prefix, folder in module.folders.items()} == {
        "": "tum-handheld-4x300-64x192-seed0-tl0-obj48-every3",
        "test-": "tum-handheld-2x300-64x192-seed1-tl0-obj48-every3"}
    # an interrupted render of a version that recorded no render_step resumes as render_step 1
    record = tmp_path / "old" / jobs.RENDERED_DIR / jobs.SETTINGS_FILE
    record.parent.mkdir(parents=True)
    settings = {"layout": "tum", "sequences": 1, "frames": 10, "size": [16, 24], "seed": 5, "motion": "handheld",
                "textureless_fraction": 0.0, "room_objects": 6}
    record.write_text(json.dumps(settings))
    jobs.generate(tmp_path / "old", "tum", 1, 10, (16, 24), 5, "handheld", workers=1, room_objects=6, resume=True)
    assert len(tum.read_sequence(tmp_path / "old" / "rgbd_dataset_synth_00", "error")) == 10


def test_an_interrupted_generate_resumes_to_the_same_files(tmp_path, monkeypatch) -> None:
    """Stopped in its third sequence, `generate(resume=True)` keeps the two finished ones and renders the rest:
    the files equal an uninterrupted run's, and no marks are left."""
    from dvo.render import jobs

    jobs.generate(tmp_path / "whole", "tum", 4, 4, (16, 48), 3, "handheld", workers=1)
    make, calls = jobs.make_sequence, []

    def stopped_in_the_third(*args, **kwargs):
        calls.append(args[3])  # the seed
        if len(calls) == 3:
            raise KeyboardInterrupt
        return make(*args, **kwargs)

    monkeypatch.setattr(jobs, "make_sequence", stopped_in_the_third)
    with pytest.raises(KeyboardInterrupt):
        jobs.generate(tmp_path / "resumed", "tum", 4, 4, (16, 48), 3, "handheld", workers=1)
    marks = sorted(p.name for p in (tmp_path / "resumed" / jobs.RENDERED_DIR).iterdir())
    assert marks == ["0", "1", jobs.SETTINGS_FILE]
    with pytest.raises(ConfigError, match="not empty"):  # without resume a non-empty folder is refused
        jobs.generate(tmp_path / "resumed", "tum", 4, 4, (16, 48), 3, "handheld", workers=1)
    with pytest.raises(ConfigError, match=r"other settings is there \(seed 3 -> 4\)"):
        jobs.generate(tmp_path / "resumed", "tum", 4, 4, (16, 48), 4, "handheld", workers=1, resume=True)
    calls.clear()
    monkeypatch.setattr(jobs, "make_sequence", lambda *a, **k: (calls.append(a[3]), make(*a, **k))[1])
    written = jobs.generate(tmp_path / "resumed", "tum", 4, 4, (16, 48), 3, "handheld", workers=1, resume=True)
    assert calls == [3002, 3003] and [p.name for p in written] == ["rgbd_dataset_synth_02", "rgbd_dataset_synth_03"]
    files = sorted(p.relative_to(tmp_path / "whole") for p in (tmp_path / "whole").rglob("*"))
    assert files == sorted(p.relative_to(tmp_path / "resumed") for p in (tmp_path / "resumed").rglob("*"))
    for name in files:
        if (tmp_path / "whole" / name).is_file():
            assert (tmp_path / "whole" / name).read_bytes() == (tmp_path / "resumed" / name).read_bytes(), name


def test_synth_resume_continues_and_refuses_flow(tmp_path, capsys) -> None:
    """`dvo synth --resume` on a finished render writes nothing new; with `--flow` it is a one-line error."""
    args = ["synth", "--out", str(tmp_path / "set"), "--layout", "tum", "--motion", "handheld", "--sequences", "2",
            "--frames", "4", "--size", "16x48"]
    assert dvo(args) == 0
    before = {p: p.read_bytes() for p in (tmp_path / "set").rglob("*") if p.is_file()}
    assert dvo([*args, "--resume"]) == 2  # finished: its marks are gone
    assert "no interrupted render to resume there" in capsys.readouterr().err
    assert {p: p.read_bytes() for p in (tmp_path / "set").rglob("*") if p.is_file()} == before
    assert dvo(["synth", "--flow", "--out", str(tmp_path / "flow"), "--resume"]) == 2
    assert "--resume applies to sequences" in capsys.readouterr().err
