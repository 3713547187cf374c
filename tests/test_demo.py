"""`dvo demo` end to end on tiny presets (the demo's three stages, composed on its own, at 32x96 with a few steps):
it renders, trains, tests and checks the real samples, writes demo.json with every section, prints both tables
whole and no library notes (the quiet console of `dvo.quiet`)."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from dvo.quiet import unexpected_warnings
from tests.test_quiet import EXPECTED
from tests.test_shipped_weights import STATED

CONF = Path(__file__).parents[1] / "conf"
DATA = "{sequences: 5, frames: 40, image_size: [32, 96], val_count: 1, seq_len: %d, stride: %d, batch_size: %d}"
TRAINER = f"trainer: {{base: {CONF}/trainer/cpu_demo.yaml, max_steps: 2, val_check_interval: 2}}\n"
PRESETS = {
    "flow.yaml": f"{TRAINER}model: {CONF}/model/demo_flow.yaml\n"
                 f"data: {{base: {CONF}/data/synthetic_flow.yaml, init_args: {{pairs: 16, image_size: [32, 96]}}}}\n"
                 "monitor: val/epe\n",
    "pairs.yaml": f"{TRAINER}model: {CONF}/model/demo_pairs.yaml\n"
                  f"data: {{base: {CONF}/data/synthetic_kitti.yaml, init_args: {DATA % (2, 1, 8)}}}\n"
                  "monitor: val/t_rel\n",
    "demo.yaml": f"{TRAINER}model: {CONF}/model/demo.yaml\n"
                 f"data: {{base: {CONF}/data/synthetic_kitti.yaml, init_args: {DATA % (5, 2, 2)}}}\n"
                 "monitor: val/t_rel\n",
}


@pytest.mark.slow
def test_the_demo_runs_end_to_end_and_says_only_what_it_means(shared_data, tmp_path):
    for name, text in PRESETS.items():
        (tmp_path / name).write_text(f"seed_everything: 0\n{text}")
    runs = tmp_path / "runs"
    env = {**os.environ, "OMP_NUM_THREADS": "1", "WANDB_MODE": "offline"}
    done = subprocess.run(
        [sys.executable, "-m", "dvo.cli", "demo", "--config", str(tmp_path / "demo.yaml"), "--pairs-config",
         str(tmp_path / "pairs.yaml"), "--flow-config", str(tmp_path / "flow.yaml"), "--runs-dir", str(runs),
         "--real-data", str(shared_data), "--", "--data.init_args.root", str(tmp_path / "data"),
         "--model.init_args.network.init_args.width", "0.0625"],
        capture_output=True, text=True, env=env, timeout=900, cwd=Path(__file__).parents[1])
    assert done.returncode == 0, done.stderr[-3000:]
    console = done.stdout + done.stderr
    assert unexpected_warnings(console, EXPECTED) == []
    for step in range(1, 7):
        assert f"{step}/6 " in console
    header = next(line for line in console.splitlines() if "speed x truth" in line)  # the real table, unfolded
    assert "RPE deg/s" in header and "rotation x truth" in header
    demo = json.loads((runs / "demo" / "demo.json").read_text())
    assert set(demo) == {"untrained", "trained", "real", "wall_s"}
    assert demo["trained"]["Avg"].keys() == {"t_rel", "r_rel", "speed_corr", "yaw_corr"}
    kitti, tum = demo["real"]["kitti-06"], demo["real"]["tum-fr1-rpy"]
    assert kitti["trained"]["speed_ratio"] > 0 and kitti["baseline"]["speed_ratio"] == pytest.approx(1.0)
    assert tum["trained"]["rotation_ratio"] == pytest.approx(STATED["tum"][2], abs=0.01)  # the shipped weights
