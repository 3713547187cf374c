"""notebooks/quickstart.ipynb runs top to bottom (on the tiny synthetic data, so that it never rots)."""

import json
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOK = Path(__file__).parents[1] / "notebooks" / "quickstart.ipynb"


@pytest.mark.slow
def test_quickstart_notebook_executes(tiny_synthetic: dict[str, str], tmp_path: Path,
                                      monkeypatch: pytest.MonkeyPatch) -> None:
    args = [arg for key, value in tiny_synthetic.items() for arg in (f"--data.init_args.{key}", value.replace("'", ""))]
    args += ["--data.init_args.seq_len", "5", "--model.init_args.network.init_args.width", "0.0625",
             "--trainer.max_steps", "3", "--trainer.val_check_interval", "3", "--trainer.enable_progress_bar", "false",
             "--trainer.enable_model_summary", "false"]
    monkeypatch.setenv("DVO_NOTEBOOK_ARGS", json.dumps(args))
    monkeypatch.setenv("DVO_NOTEBOOK_RUNS", str(tmp_path / "runs"))
    monkeypatch.setenv("WANDB_MODE", "disabled")
    notebook = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(notebook, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(NOTEBOOK.parent)}}
                   ).execute()
    outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.outputs]
    assert not [o for o in outputs if o.output_type == "error"]
    assert sum("image/png" in o.get("data", {}) for o in outputs) == 4  # trajectory, alpha, beta, salience
    assert (tmp_path / "runs" / "quickstart" / "predictions" / "02.txt").is_file()
