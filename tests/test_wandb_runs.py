"""wandb (offline) logging: every run directory gets its own wandb run, also when several commands run in
one process (the demo's stages)."""

from __future__ import annotations

from pathlib import Path

import pytest

from dvo.cli import main


def test_runs_in_one_process_log_to_their_own_offline_wandb_runs(tiny_fit_args: list[str],
                                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    wandb = pytest.importorskip("wandb")
    monkeypatch.setenv("WANDB_MODE", "offline")
    flag = tiny_fit_args.index("--wandb")
    args = [*tiny_fit_args[:flag], "--wandb", "true", *tiny_fit_args[flag + 2:]]
    runs = Path(args[args.index("--runs_dir") + 1])
    for name in ("first", "second"):
        assert main(["fit", *args, "--name", name]) == 0
        assert wandb.run is None, f"{name}'s wandb run is still open after its command returned"
    ids = set()
    for name in ("first", "second"):
        run_id = (runs / name / "wandb_id").read_text().strip()
        folders = sorted((runs / name / "wandb").glob(f"offline-run-*-{run_id}"))
        assert len(folders) == 1, f"{name}: wandb folders {folders}"
        assert (folders[0] / f"run-{run_id}.wandb").stat().st_size > 0
        ids.add(run_id)
    assert len(ids) == 2
