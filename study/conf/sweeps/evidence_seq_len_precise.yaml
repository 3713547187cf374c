# Sequence length (Tables 6-7) with precise BatchNorm statistics (`--precise_bn_batches 100`, as
# evidence_ablation_precise.yaml): the full model trained and tested on windows of T = 5, 7, 9 frames from the
# same stage-1 weights, 3 seeds; T = 11 is evidence_ablation_precise's `full` cells.
name: evidence_seq_len_precise
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0, --precise_bn_batches, "100"]
grid:
  data.init_args.seq_len: [5, 7, 9]
  seed_everything: [0, 1, 2]
labels:
  data.init_args.seq_len: T
  seed_everything: seed
test: true
