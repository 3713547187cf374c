#!/usr/bin/env bash
# The synthetic benchmark of docs/results.md, end to end (about 40 minutes on an idle 2-core CPU).
# Every step resumes: run the script again after an interruption.
set -euo pipefail
cd "$(dirname "$0")/.."
DVO=.venv/bin/dvo
SYN=data/synthetic
# 1. The ablation (4 cells, 2 seeds) and sequence-length (3 cells; T = 11 is the ablation's full cell) sweeps.
$DVO sweep conf/sweeps/bench_ablation.yaml --runs-dir runs
$DVO sweep conf/sweeps/bench_ablation_seed1.yaml --runs-dir runs   # the same ablation, a second seed
$DVO sweep conf/sweeps/bench_seq_len.yaml --runs-dir runs
# 2. The classic baseline on the same test sequences (the datasets the preset rendered) ...
$DVO baseline --dataset kitti --root $SYN/kitti-car-6x300-64x192-seed0-tl0 --sequences 04 05 --patch-size 11 \
  --out runs/baseline/synthetic
$DVO baseline --dataset tum --root $SYN/tum-handheld-6x300-64x192-seed1-tl0.3 \
  --sequences rgbd_dataset_synth_04 rgbd_dataset_synth_05 --patch-size 11 --out runs/baseline/synthetic
# ... and on the real KITTI 06 and TUM fr1/rpy frames.
$DVO baseline --dataset kitti --root ../shared/data/kitti/dataset --camera image_0 --sequences 06 \
  --out runs/baseline/real-kitti
$DVO baseline --dataset tum --root ../shared/data/tum --sequences rgbd_dataset_freiburg1_rpy \
  --out runs/baseline/real-tum
# 3. The tables and plots.
$DVO report runs/bench_ablation runs/bench_ablation_seed1 runs/bench_seq_len --baseline runs/baseline/synthetic --out docs/results
