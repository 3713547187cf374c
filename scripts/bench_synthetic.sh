#!/usr/bin/env bash
# The synthetic benchmark of docs/results.md, end to end (see docs/results.md for the wall time on an idle 2-core
# CPU; two cells train at a time, one thread each).
# Every step resumes: run the script again after an interruption.
set -euo pipefail
cd "$(dirname "$0")/.."
DVO=.venv/bin/dvo
SYN=data/synthetic
# 1. The ablation (4 modes; KITTI layout 3 seeds, TUM layout 1) and sequence-length (T = 5, 7, 9; KITTI
#    layout 2 seeds, TUM layout 1; T = 11 is the ablation's full cells) sweeps, two cells at a time; then
#    the learning-rate check (two tracking cells with a decaying rate).
for sweep in bench_ablation bench_seq_len bench_ablation_tum bench_seq_len_tum bench_lr_decay; do
  $DVO sweep conf/sweeps/$sweep.yaml --runs-dir runs --jobs 2
done
# 2. The classic baseline on the same test sequences (the datasets the preset rendered) ...
$DVO baseline --dataset kitti --root $SYN/kitti-car-22x200-64x192-seed0-tl0 --sequences 20 21 --patch-size 11 \
  --out runs/baseline/synthetic
$DVO baseline --dataset tum --root $SYN/tum-handheld-22x200-64x192-seed1-tl0.3 \
  --sequences rgbd_dataset_synth_20 rgbd_dataset_synth_21 --patch-size 11 --out runs/baseline/synthetic
# ... and on the real KITTI 06 and TUM fr1/rpy frames.
$DVO baseline --dataset kitti --root ../shared/data/kitti/dataset --camera image_0 --sequences 06 \
  --out runs/baseline/real-kitti
$DVO baseline --dataset tum --root ../shared/data/tum --sequences rgbd_dataset_freiburg1_rpy \
  --out runs/baseline/real-tum
# 3. The tables and plots.
$DVO report runs/bench_ablation runs/bench_seq_len runs/bench_ablation_tum runs/bench_seq_len_tum runs/bench_lr_decay \
  --baseline runs/baseline/synthetic --plot-seed 0 --out docs/results
