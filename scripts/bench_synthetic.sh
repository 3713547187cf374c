#!/usr/bin/env bash
# The evidence of docs/results.md, end to end: the paper's ablation, sequence-length and attention-temperature
# comparisons on networks that read motion (the demo's staged recipe), tested on 6 unseen sequences of 500
# frames, the classic baseline on the same sequences, and the tables. Wall time on an idle 2-core CPU: see
# docs/results.md. Every step resumes: run the script again after an interruption (finished cells are skipped,
# interrupted ones continue from their last.ckpt).
set -euo pipefail
cd "$(dirname "$0")/.."
DVO=.venv/bin/dvo
# 1. Stage 0 (FlowNetS on rendered flow) and stage 1 (Tracking on random pairs): one run each, shared by
#    every cell below.
$DVO sweep conf/sweeps/evidence_flow.yaml --runs-dir runs
$DVO sweep conf/sweeps/evidence_pairs.yaml --runs-dir runs
# 2. Stage 2 sweeps from stage 1's weights, two cells at a time (one thread each).
for sweep in evidence_ablation evidence_seq_len evidence_temperature; do
  $DVO sweep conf/sweeps/$sweep.yaml --runs-dir runs --jobs 2
done
# 3. The untrained networks on the same test sequences (the statistics fitted, the weights at initialisation),
#    then the TUM layout: stage 1, the untrained network and stage 2.
[ -f runs/evidence_untrained/results.json ] || $DVO test --config conf/demo.yaml --config conf/overlays/evidence.yaml \
  --name evidence_untrained --runs_dir runs --wandb false
TUM=(--config conf/demo.yaml --config conf/overlays/evidence.yaml --config conf/overlays/evidence_tum.yaml)
$DVO sweep conf/sweeps/evidence_tum_pairs.yaml --runs-dir runs
[ -f runs/evidence_tum_untrained/results.json ] || $DVO test "${TUM[@]}" --name evidence_tum_untrained \
  --runs_dir runs --wandb false
$DVO sweep conf/sweeps/evidence_tum_ablation.yaml --runs-dir runs --jobs 2
# 4. The classic baseline on the same test sequences (the cells name them test-NN; a view of the rendered
#    test set under those names) and on the real KITTI 06 and TUM fr1/rpy frames.
TEST=data/synthetic/kitti-car-6x500-64x192-seed1-tl0
VIEW=runs/baseline/evidence-test-set
mkdir -p $VIEW/sequences $VIEW/poses
for i in 00 01 02 03 04 05; do
  ln -sfn "$PWD/$TEST/sequences/$i" $VIEW/sequences/test-$i
  ln -sf "$PWD/$TEST/poses/$i.txt" $VIEW/poses/test-$i.txt
done
$DVO baseline --dataset kitti --root $VIEW --sequences test-00 test-01 test-02 test-03 test-04 test-05 \
  --patch-size 11 --out runs/baseline/evidence
$DVO baseline --dataset kitti --root ../shared/data/kitti/dataset --camera image_0 --sequences 06 \
  --out runs/baseline/real-kitti
$DVO baseline --dataset tum --root ../shared/data/tum --sequences rgbd_dataset_freiburg1_rpy \
  --out runs/baseline/real-tum
# 4b. Texture-less stretches: the seed-0 cells of the ablation tested on 3 sequences of 500 frames with 30 %
#     texture-less (`dvo test` of their checkpoints on another test set), and the baseline on the same frames.
for mode in tracking no_temporal no_spatial full; do
  [ -f runs/textureless-$mode-seed0/results.json ] || $DVO test --config runs/evidence_ablation-$mode-seed0/config.yaml \
    --ckpt_path runs/evidence_ablation-$mode-seed0/checkpoints/last.ckpt --data.init_args.test_count 3 \
    --data.init_args.test_textureless_fraction 0.3 --name textureless-$mode-seed0 --runs_dir runs --wandb false
done
TL=data/synthetic/kitti-car-3x500-64x192-seed1-tl0.3
TLVIEW=runs/baseline/textureless-test-set
mkdir -p $TLVIEW/sequences $TLVIEW/poses
for i in 00 01 02; do
  ln -sfn "$PWD/$TL/sequences/$i" $TLVIEW/sequences/test-$i
  ln -sf "$PWD/$TL/poses/$i.txt" $TLVIEW/poses/test-$i.txt
done
$DVO baseline --dataset kitti --root $TLVIEW --sequences test-00 test-01 test-02 --patch-size 11 \
  --out runs/baseline/textureless
# 5. The tables and plots.
$DVO report runs/evidence_ablation runs/evidence_seq_len runs/evidence_temperature \
  --baseline runs/baseline/evidence --plot-seed 0 --out docs/results
$DVO report runs/textureless-{tracking,no_temporal,no_spatial,full}-seed0 --baseline runs/baseline/textureless \
  --out docs/results/textureless
$DVO report runs/evidence_tum_ablation --plot-seed 0 --out docs/results/tum
# The untrained networks have no checkpoint to predict from: their test metrics are in runs/evidence{,_tum}_untrained/results.json.
