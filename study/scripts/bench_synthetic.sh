#!/usr/bin/env bash
# The evidence of study/notebook.md, end to end: the paper's ablation, sequence-length and attention-temperature
# comparisons on networks that read motion (the demo's staged recipe), tested on 6 unseen sequences of 500
# frames, the classic baseline on the same sequences, the TUM layout, and the tables. Wall time on an idle
# 2-core CPU: see study/notebook.md. Every step resumes: run the script again after an interruption (finished
# cells are skipped, interrupted ones continue from their last.ckpt).
#
#   study/scripts/bench_synthetic.sh                 # every part, in this order
#   study/scripts/bench_synthetic.sh tum report-tum  # only the named parts
#
# Parts: kitti (stages 0-1, stage 1 also at 128x384, the stage-2 sweeps, the untrained network), baseline,
# textureless, tum (stage 0, the TUM-layout stage 1, its untrained network and ablation), tum-furnished (the same
# in rooms of 48 furniture boxes), tum-probes (the controlled probes of the TUM stage 1 in study/notebook.md; not in the
# default list), report, report-tum, report-tum-furnished.
set -euo pipefail
cd "$(dirname "$0")/../.."
DVO=${DVO:-.venv/bin/dvo}
PYTHON=${PYTHON:-.venv/bin/python}
KITTI=(--config conf/demo.yaml --config study/conf/experiments/evidence.yaml)
TUM=("${KITTI[@]}" --config study/conf/experiments/evidence_tum.yaml)

# Stage 0 (FlowNetS on rendered flow): one run shared by both layouts.
stage0() { $DVO sweep study/conf/sweeps/evidence_flow.yaml --runs-dir runs; }

kitti() {
  stage0
  # Stage 1 (Tracking on random pairs): one run, the start of every stage-2 cell.
  $DVO sweep study/conf/sweeps/evidence_pairs.yaml --runs-dir runs
  # The same at 128x384 (conv6 2x6), the start of evidence_ablation_map2x6's cells.
  $DVO sweep study/conf/sweeps/evidence_pairs_map2x6.yaml --runs-dir runs
  # Stage 2 sweeps from stage 1's weights, two cells at a time (one thread each).
  for sweep in evidence_ablation evidence_seq_len evidence_temperature evidence_similarity \
               evidence_tracking_local evidence_ablation_absolute evidence_stage2_long \
               evidence_stage2_long_absolute evidence_ablation_precise evidence_seq_len_precise \
               evidence_ablation_absolute_precise evidence_ablation_map2x6 evidence_attention_map2x6; do
    $DVO sweep study/conf/sweeps/$sweep.yaml --runs-dir runs --jobs 2
  done
  precise_bn
  interventions
  # The untrained network on the same test sequences (the statistics fitted, the weights at initialisation).
  [ -f runs/evidence_untrained/results.json ] || $DVO test "${KITTI[@]}" --name evidence_untrained \
    --runs_dir runs --wandb false
}

# What the memory and Refining change at test time (study/scripts/interventions.py): writes <out> from the last.ckpt of
# each run folder given; skipped once <out> exists.
intervene() {
  local out=$1 ckpts=() run
  shift
  [ -f "$out" ] && return
  for run in "$@"; do ckpts+=(--ckpt "$run/checkpoints/last.ckpt"); done
  $PYTHON study/scripts/interventions.py "${ckpts[@]}" --out "$out"
}

interventions() {  # every cell that has a memory, with the checkpoints' statistics
  intervene runs/interventions.json runs/evidence_ablation{,_absolute}-{no_temporal,no_spatial,full}-seed? \
    runs/evidence_{temperature,similarity}-seed? runs/evidence_stage2_long-full-seed0 \
    runs/evidence_stage2_long_absolute-seed0
  # With precise statistics (last.ckpt carries them), at 64x192 and on the 2x6 map (128x384).
  intervene runs/interventions_precise.json runs/evidence_ablation_precise-full-seed? \
    runs/evidence_ablation_precise-{no_spatial,no_temporal}-seed0
  intervene runs/interventions_map2x6.json runs/evidence_ablation_map2x6-full-seed? \
    runs/evidence_ablation_map2x6-{no_spatial,no_temporal}-seed0 runs/evidence_attention_map2x6-{cosine,centred}-seed?
}

precise_bn() {  # the precise-BN ablation's checkpoints as trained, scored with both statistics (the same weights)
  [ -f runs/precise_bn.json ] && return
  local ckpts=()
  for run in runs/evidence_ablation_precise-{tracking,no_temporal,no_spatial,full}-seed?; do
    ckpts+=(--ckpt "$run/checkpoints/running_bn.ckpt")
  done
  $PYTHON study/scripts/precise_bn.py "${ckpts[@]}" --out runs/precise_bn.json
}

tum() {
  stage0
  $DVO sweep study/conf/sweeps/evidence_tum_pairs.yaml --runs-dir runs
  [ -f runs/evidence_tum_untrained/results.json ] || $DVO test "${TUM[@]}" --name evidence_tum_untrained \
    --runs_dir runs --wandb false
  $DVO sweep study/conf/sweeps/evidence_tum_ablation.yaml --runs-dir runs --jobs 2
}

# The untrained network (statistics fitted, weights at initialisation) on the furnished 128x192 test set, run
# <name>, with the extra options given (another size among them); skipped once it has results.
furnished_untrained() {  # furnished_untrained <name> [options]
  local name=$1
  shift
  [ -f "runs/$name/results.json" ] || $DVO test "${TUM[@]}" --config study/conf/experiments/evidence_tum_furnished.yaml \
    --data.init_args.image_size "[128, 192]" --data.init_args.sequences 164 "$@" --name "$name" --runs_dir runs \
    --wandb false
}

# The probes of why the TUM-layout stage 1 does not read the translation (study/notebook.md, "TUM layout"): one
# change each against evidence_tum_pairs; the stage-1 checkpoint itself tested on the ablation's test set.
tum-probes() {
  stage0
  tum_stage1=(--config conf/stages/demo_pairs.yaml --config study/conf/experiments/evidence_tum.yaml)
  for sweep in evidence_tum_probe evidence_tum_probe_size evidence_tum_probe_data evidence_tum_probe_clutter \
               evidence_tum_probe_furnished_size evidence_tum_probe_furnished_steps evidence_tum_probe_furnished_data \
               evidence_tum_probe_furnished_long evidence_tum_probe_furnished_rooms evidence_tum_flow \
               evidence_tum_probe_furnished_flow evidence_tum_probe_furnished_seeds evidence_tum_probe_furnished_rate; do
    $DVO sweep study/conf/sweeps/$sweep.yaml --runs-dir runs
  done
  # The control and its change side by side, one thread each (as measured).
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_phases.yaml --runs-dir runs --jobs 2
  # Width 1/4: its own stage 0, then three seeds, two at a time.
  $DVO sweep study/conf/sweeps/evidence_flow_wide.yaml --runs-dir runs
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_width.yaml --runs-dir runs --jobs 2
  # The 6,000-step probe at two more seeds.
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_long_seeds.yaml --runs-dir runs --jobs 2
  # The SE(3) head pooling into a 2x3 grid, and the frames at 256x384, three seeds each.
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_grid.yaml --runs-dir runs --jobs 2
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_frames256.yaml --runs-dir runs --jobs 2
  # The 2x3 grid head at 256x384, one change against the 256x384 probe.
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_frames256_grid.yaml --runs-dir runs --jobs 2
  # Twice the steps at 256x384, one change against the 256x384 probe (about 100 min a cell, two side by side).
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_frames256_long.yaml --runs-dir runs --jobs 2
  # Twice the steps and twice the rooms together at 256x384 (324 sequences; about 100 min a cell, 35 min rendering).
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_frames256_rooms.yaml --runs-dir runs --jobs 2
  [ -f runs/evidence_tum_pairs_test/results.json ] || $DVO test "${tum_stage1[@]}" --name evidence_tum_pairs_test \
    --runs_dir runs --wandb false --ckpt_path runs/evidence_tum_pairs-seed0/checkpoints/last.ckpt
  # The untrained network on the furnished 128x192 test set of the last probes, also read at 5 Hz (the rate
  # probe's test) and at width 1/4 (the width probe's).
  furnished_untrained evidence_tum_furnished128_untrained
  furnished_untrained evidence_tum_furnished128_5hz_untrained --data.init_args.frame_step 6
  furnished_untrained evidence_tum_furnished128_wide_untrained --model.init_args.network.init_args.width 0.25
  furnished_untrained evidence_tum_furnished256_untrained --data.init_args.image_size "[256, 384]" \
    --data.init_args.render_step 3 --data.init_args.frame_step 1
  directions
}

# How much of each step's direction two frames show the classic baseline at 128x192 (also 5 Hz, and 256x384
# frames downsampled) and at 256x384 (the 10 Hz frames the 256x384 probe rendered), on the 6 test paths.
directions() {
  local axes=("$PYTHON" study/scripts/translation_axes.py --baseline --dataset tum)
  local small=data/synthetic/tum-handheld-6x600-128x192-seed11-tl0-obj48
  local large=data/synthetic/tum-handheld-6x600-256x384-seed11-tl0-obj48-every3
  local paths=(rgbd_dataset_synth_00 rgbd_dataset_synth_01 rgbd_dataset_synth_02 rgbd_dataset_synth_03
               rgbd_dataset_synth_04 rgbd_dataset_synth_05)
  "${axes[@]}" --root $small --frame-step 3 --sequences "${paths[@]}"
  "${axes[@]}" --root $small --frame-step 6 --sequences "${paths[@]}"
  "${axes[@]}" --root $large --sequences "${paths[@]}"
  "${axes[@]}" --root $large --size 128x192 --sequences "${paths[@]}"
}

# The TUM layout in furnished rooms at 128x192 (48 boxes a room, study/conf/experiments/evidence_tum_furnished.yaml):
# stage 1 is the control cell of the phases probe (160 rooms, 3,000 steps), then the untrained network and the
# ablation on the furnished test set.
tum-furnished() {
  stage0
  $DVO sweep study/conf/sweeps/evidence_tum_probe_furnished_phases.yaml --runs-dir runs --jobs 2
  furnished_untrained evidence_tum_furnished128_untrained
  $DVO sweep study/conf/sweeps/evidence_tum_furnished_ablation.yaml --runs-dir runs --jobs 2
}

# A view of a rendered test set under the names the cells give its sequences (test-NN).
test_view() {  # test_view <rendered set> <view> <count>
  mkdir -p "$2/sequences" "$2/poses"
  for ((i = 0; i < $3; i++)); do
    local n; n=$(printf %02d "$i")
    ln -sfn "$PWD/$1/sequences/$n" "$2/sequences/test-$n"
    ln -sf "$PWD/$1/poses/$n.txt" "$2/poses/test-$n.txt"
  done
}

# The classic baseline on the evidence test sequences and on the real KITTI 06 and TUM fr1/rpy frames.
baseline() {
  test_view data/synthetic/kitti-car-6x500-64x192-seed1-tl0 runs/baseline/evidence-test-set 6
  $DVO baseline --dataset kitti --root runs/baseline/evidence-test-set \
    --sequences test-00 test-01 test-02 test-03 test-04 test-05 --patch-size 11 --out runs/baseline/evidence
  $DVO baseline --dataset kitti --root ../shared/data/kitti/dataset --camera image_0 --sequences 06 \
    --out runs/baseline/real-kitti
  $DVO baseline --dataset tum --root ../shared/data/tum --sequences rgbd_dataset_freiburg1_rpy \
    --out runs/baseline/real-tum
}

# Texture-less stretches: the ablation's cells tested on 3 sequences of 500 frames with 30 % texture-less
# (`dvo test` of their checkpoints on another test set), the same for the precise-BN ablation, and the baseline
# on the same frames.
textureless() {
  textureless_tests evidence_ablation textureless
  textureless_tests evidence_ablation_precise textureless_precise
  test_view data/synthetic/kitti-car-3x500-64x192-seed1-tl0.3 runs/baseline/textureless-test-set 3
  $DVO baseline --dataset kitti --root runs/baseline/textureless-test-set --sequences test-00 test-01 test-02 \
    --patch-size 11 --out runs/baseline/textureless
}

textureless_tests() {  # textureless_tests <sweep> <name of the test runs>
  for mode in tracking no_temporal no_spatial full; do
    for seed in 0 1 2; do
      local run=$1-$mode-seed$seed name=$2-$mode-seed$seed
      [ -f runs/$name/results.json ] || $DVO test --config runs/$run/config.yaml \
        --ckpt_path runs/$run/checkpoints/last.ckpt --data.init_args.test_count 3 \
        --data.init_args.test_textureless_fraction 0.3 --name $name --runs_dir runs --wandb false
    done
  done
}

# The tables and plots. The untrained networks have no checkpoint to predict from: their test metrics are in
# runs/evidence{,_tum}_untrained/results.json.
report() {
  $DVO report runs/evidence_ablation runs/evidence_seq_len runs/evidence_temperature runs/evidence_similarity \
    runs/evidence_tracking_local runs/evidence_ablation_absolute runs/evidence_stage2_long{,_absolute} \
    runs/evidence_ablation_precise runs/evidence_seq_len_precise \
    --baseline runs/baseline/evidence --plot-seed 0 --out study/results
  $DVO report runs/evidence_ablation_map2x6 runs/evidence_attention_map2x6 --plot-seed 0 --out study/results/map2x6
  $DVO report runs/textureless-* --baseline runs/baseline/textureless --out study/results/textureless
  $DVO report runs/textureless_precise-* --baseline runs/baseline/textureless --out study/results/textureless_precise
}
report-tum() { $DVO report runs/evidence_tum_ablation --plot-seed 0 --out study/results/tum; }
report-tum-furnished() {
  $DVO report runs/evidence_tum_furnished_ablation --plot-seed 0 --out study/results/tum_furnished
}

parts=("$@")
[ ${#parts[@]} -gt 0 ] || parts=(kitti baseline textureless tum tum-furnished report report-tum report-tum-furnished)
for part in "${parts[@]}"; do
  case $part in
    kitti | tum | tum-furnished | tum-probes | baseline | textureless | report | report-tum | report-tum-furnished)
      "$part" ;;
    *) echo "bench_synthetic.sh: unknown part '$part' (kitti, tum, tum-furnished, tum-probes, baseline," \
         "textureless, report, report-tum, report-tum-furnished)" >&2
       exit 2 ;;
  esac
done
