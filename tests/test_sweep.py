"""`dvo sweep` cell scheduling without training: the CPU threads each parallel cell gets."""

import os
from pathlib import Path

import pytest
import yaml

from dvo import sweep


def _grid(tmp_path: Path) -> Path:
    path = tmp_path / "grid.yaml"
    spec = {"name": "grid", "configs": ["conf/demo.yaml"], "grid": {"seed_everything": [0, 1]}}
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.fixture
def launched(monkeypatch: pytest.MonkeyPatch) -> list[tuple[str, str | None]]:
    """Cells 'run' by recording their name and the OMP_NUM_THREADS they would inherit."""
    seen = []
    monkeypatch.setattr(sweep, "is_finished", lambda spec: False)
    monkeypatch.setattr(sweep, "execute", lambda spec: seen.append((spec.name, os.environ.get("OMP_NUM_THREADS"))))
    monkeypatch.setattr(os, "cpu_count", lambda: 4)  # dvo.runner.shared_cores divides them
    monkeypatch.setenv("OMP_NUM_THREADS", "restored after the test")
    return seen


def test_parallel_cells_share_the_cores(launched, monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("OMP_NUM_THREADS")
    assert sweep.main([str(_grid(tmp_path)), "--runs-dir", str(tmp_path / "runs"), "--jobs", "2"]) == 0
    assert sorted(launched) == [("grid-seed_everything0", "2"), ("grid-seed_everything1", "2")]


def test_threads_the_user_set_are_kept(launched, tmp_path) -> None:
    os.environ["OMP_NUM_THREADS"] = "3"
    sweep.main([str(_grid(tmp_path)), "--runs-dir", str(tmp_path / "runs"), "--jobs", "2"])
    assert {threads for _, threads in launched} == {"3"}


def test_one_job_leaves_the_threads_alone(launched, monkeypatch, tmp_path) -> None:
    monkeypatch.delenv("OMP_NUM_THREADS")
    sweep.main([str(_grid(tmp_path)), "--runs-dir", str(tmp_path / "runs")])
    assert {threads for _, threads in launched} == {None}
