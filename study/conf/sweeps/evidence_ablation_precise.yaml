# The ablation (evidence_ablation.yaml) with one change: the BatchNorm statistics of each cell's final checkpoint
# recomputed over 100 training batches, flip-balanced (`--precise_bn_batches 100`, docs/training.md), so the test
# reads the weights learned rather than the statistics of the last few batches (study/notebook.md, "BatchNorm
# statistics: where the checkpoint noise comes from"). Training is the same as the ablation's, step for step.
name: evidence_ablation_precise
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0, --precise_bn_batches, "100"]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
