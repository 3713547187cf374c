#!/usr/bin/env bash
# Does the demo's checkpoint read motion on sequences rendered with seeds it never trained on?
# After `make demo`: renders 2 car sequences for each seed below (same renderer and size, other seeds),
# predicts them with `dvo predict-seq` and scores them with `dvo evaluate` (KITTI drift and the per-frame
# speed and yaw-rate correlations). Writes runs/demo/unseen-seed<S>/{00,01}.txt and eval.json.
set -euo pipefail
cd "$(dirname "$0")/.."
DVO=.venv/bin/dvo
CKPT=${CKPT:-runs/demo/checkpoints/last.ckpt}
for seed in ${SEEDS:-7 9}; do
  data=data/unseen-seed$seed
  out=runs/demo/unseen-seed$seed
  [ -f "$data/poses/01.txt" ] || $DVO synth --out "$data" --layout kitti --sequences 2 --frames 200 --size 64x192 \
    --seed "$seed" --motion car
  $DVO predict-seq --ckpt "$CKPT" --dataset kitti --root "$data" --sequences 00 01 --out "$out"
  $DVO evaluate --gt-dir "$data/poses" --est-dir "$out" --format kitti --json "$out/eval.json"
done
