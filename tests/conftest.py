"""Shared fixtures."""

import os
from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real dataset samples in ../shared/data (relative to the project root); skips when absent."""
    root = (Path(__file__).parents[1] / ".." / "shared" / "data").resolve()
    if not root.is_dir():
        pytest.skip(f"real sample data not found at {root} (expected ../shared/data beside the project)")
    return root


os.environ.setdefault("WANDB_MODE", "disabled")

DEMO_CONFIG = Path(__file__).parents[1] / "conf" / "demo.yaml"


@pytest.fixture(scope="session")
def tiny_synthetic(tmp_path_factory: pytest.TempPathFactory) -> dict[str, str]:
    """A tiny synthetic KITTI-layout dataset (3 sequences x 160 frames at 32x96), rendered once per session.

    Returns the data options of `conf/demo.yaml` that point a run at it.
    """
    from dvo.data.datamodules import SyntheticDataModule

    root = tmp_path_factory.mktemp("synthetic")
    options = {"root": str(root), "sequences": 3, "frames": 160, "image_size": [32, 96], "val_count": 1}
    SyntheticDataModule(**options, cache_dir=str(root / "cache")).generate()
    return {**{k: str(v) for k, v in options.items()}, "cache_dir": str(root / "cache")}


def fit_args(data: dict[str, str], runs_dir: Path) -> list[str]:
    """`dvo fit` options of a run that takes seconds: the demo preset on the data options `data` (those of
    `tiny_synthetic`), width 1/16, 6 steps, run directories in `runs_dir`."""
    args = ["--config", str(DEMO_CONFIG), "--runs_dir", str(runs_dir), "--wandb", "false"]
    for key, value in data.items():
        args += [f"--data.init_args.{key}", value.replace("'", "")]
    return [
        *args,
        "--data.init_args.seq_len", "5",
        "--model.init_args.network.init_args.width", "0.0625",
        "--trainer.max_steps", "6",
        "--trainer.val_check_interval", "3",
        "--trainer.log_every_n_steps", "1",
        "--trainer.enable_progress_bar", "false",
        "--trainer.enable_model_summary", "false",
    ]


@pytest.fixture
def tiny_fit_args(tiny_synthetic: dict[str, str], tmp_path: Path) -> list[str]:
    """`dvo fit` options of a run that takes seconds (`fit_args`), run directories under `tmp_path/runs`."""
    return fit_args(tiny_synthetic, tmp_path / "runs")
