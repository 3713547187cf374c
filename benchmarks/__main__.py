"""Run every `benchmarks/bench_*.py` module and write `benchmarks/results.json` and `results.md`.

Each module defines `run() -> list[Result]`. `python -m benchmarks metrics model` runs only those and
keeps the other suites' figures of the previous `results.json`.
"""

from __future__ import annotations

import importlib
import json
import pkgutil
import platform
import sys
import time
from pathlib import Path

import torch

HERE = Path(__file__).resolve().parent


def _modules(selected: list[str]) -> list[str]:
    names = sorted(m.name for m in pkgutil.iter_modules([str(HERE)]) if m.name.startswith("bench_"))
    if selected:
        names = [n for n in names if n.removeprefix("bench_") in selected]
    return names


def main(argv: list[str] | None = None) -> int:
    selected = list(sys.argv[1:] if argv is None else argv)
    results = []
    previous = HERE / "results.json"
    if selected and previous.is_file():  # keep the suites not run now
        kept = json.loads(previous.read_text())["results"]
        results = [r for r in kept if r["suite"] not in {n.removeprefix("bench_") for n in _modules(selected)}]
    for name in _modules(selected):
        start = time.perf_counter()
        module = importlib.import_module(f"benchmarks.{name}")
        rows = module.run()
        print(f"{name}: {len(rows)} figures in {time.perf_counter() - start:.1f} s")
        results.extend(r.as_dict() for r in rows)
    machine = {
        "python": platform.python_version(),
        "torch": torch.__version__,
        "cpu_threads": torch.get_num_threads(),
        "device": torch.cuda.get_device_name() if torch.cuda.is_available() else "cpu",
        "platform": platform.platform(),
    }
    out = {"machine": machine, "results": results}
    (HERE / "results.json").write_text(json.dumps(out, indent=2) + "\n")
    lines = [
        f"Machine: {machine['device']}, {machine['cpu_threads']} threads, torch {machine['torch']}",
        "",
        "| suite | benchmark | value | unit | note |",
        "|---|---|---:|---|---|",
    ]
    lines += [f"| {r['suite']} | {r['name']} | {r['value']:.4g} | {r['unit']} | {r['note']} |" for r in results]
    (HERE / "results.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
