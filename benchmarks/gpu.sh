#!/usr/bin/env bash
# The GPU check of the project (benchmarks/gpu_check.py): inference ms/frame of the paper-width network at
# 1280x384 for T = 5 and 11, training steps/s of the paper preset with and without torch.compile and bf16,
# a 2-step DDP fit when there are several GPUs; writes benchmarks/gpu_results.json. Refuses (exit status 2)
# where there is no CUDA device. About 5-10 minutes on one H100 (the compiles included).
set -euo pipefail
cd "$(dirname "$0")/.."
PYTHON=${PYTHON:-.venv/bin/python}
exec "$PYTHON" -m benchmarks.gpu_check "$@"
