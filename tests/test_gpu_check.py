"""benchmarks/gpu.sh: refuses cleanly without CUDA; its code runs end to end on the CPU (small network)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
import torch

from benchmarks import gpu_check

ROOT = Path(__file__).parents[1]


@pytest.mark.skipif(torch.cuda.is_available(), reason="this machine has CUDA: the script would run")
def test_gpu_script_refuses_without_cuda(tmp_path):
    out = tmp_path / "gpu_results.json"
    done = subprocess.run(["bash", str(ROOT / "benchmarks" / "gpu.sh"), "--out", str(out)],
                          env={"PYTHON": sys.executable, "PATH": "/usr/bin:/bin"}, capture_output=True, text=True)
    assert done.returncode == 2
    assert "no CUDA device here" in done.stderr and "Traceback" not in done.stderr
    assert not out.exists()


@pytest.mark.slow
def test_gpu_check_runs_on_the_cpu_and_writes_every_figure(tmp_path):
    out = tmp_path / "gpu.json"
    assert gpu_check.main(["--device", "cpu", "--tiny", "--backend", "aot_eager", "--out", str(out)]) == 0
    report = json.loads(out.read_text())
    figures = {r["name"]: r for r in report["results"]}
    for variant in gpu_check.VARIANTS:
        for T in (5, 11):
            row = figures[f"inference {variant} T={T}"]
            assert row["value"] > 0 and row["unit"] == "ms/frame"
            assert row["extra"]["max_translation_diff_m"] < 0.05  # bf16 rounds; the same network otherwise
        assert figures[f"inference {variant} T11/T5"]["value"] > 0
        assert figures[f"training {variant}"]["value"] > 0
    assert figures["inference eager T=5"]["extra"]["max_translation_diff_m"] == 0  # the reference itself
    assert figures["ddp 2-step fit"]["value"] is None and "not run" in figures["ddp 2-step fit"]["note"]
