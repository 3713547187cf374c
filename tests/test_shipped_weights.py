"""The networks in weights/ are what weights/README.md says: the files it lists with their sha256, each loads with
no run folder for its own layout and camera, and on the real sample of its layout it gives the figures the README
(and the README's real-footage section) states."""

import re
from pathlib import Path

import pytest

from dvo.data.cache import file_sha256
from dvo.inference import load_network
from dvo.real_footage import REAL_SAMPLES, WEIGHTS, check_sample, layout_of

ROOT = Path(__file__).parents[1]
README = ROOT / "weights" / "README.md"
CAMERA_SIZE = {"kitti": [64, 192], "tum": [96, 128]}
# weights/README.md, "How far from real footage": the trained rows (speed x truth, total turn deg, rotation x truth)
STATED = {"kitti": (1.09, -3.3, 1.45), "tum": (0.12, -76.1, 1.25)}


@pytest.mark.parametrize("layout", WEIGHTS)
def test_each_file_is_listed_with_its_sha256(layout):
    path = ROOT / WEIGHTS[layout]
    rows = [line for line in README.read_text().splitlines() if line.startswith(f"| `{path.name}`")]
    assert len(rows) == 1, f"{path.name} is not listed once in {README}"
    assert re.search(rf"`{file_sha256(path)}`", rows[0]), f"{README}: the sha256 of {path.name} is not its file's"


@pytest.mark.parametrize("layout", WEIGHTS)
def test_each_loads_without_a_run_folder_for_its_layout_and_camera(layout):
    network = load_network(ROOT / WEIGHTS[layout])
    assert layout_of(network) == layout
    assert network.camera is not None and list(network.camera.size) == CAMERA_SIZE[layout]


@pytest.mark.slow
@pytest.mark.parametrize("layout", WEIGHTS)
def test_each_gives_the_stated_figures_on_its_real_sample(layout, shared_data):
    sample = next(s for s in REAL_SAMPLES if s.dataset == layout)
    figures = check_sample(sample, shared_data, {"trained": load_network(ROOT / WEIGHTS[layout])},
                           baseline=False)["trained"]
    speed, turn, rotation = STATED[layout]
    assert figures["speed_ratio"] == pytest.approx(speed, abs=0.01)
    assert figures["turn_deg"] == pytest.approx(turn, abs=0.1)
    assert figures["rotation_ratio"] == pytest.approx(rotation, abs=0.01)
