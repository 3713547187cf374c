# Sequence length (Tables 6-7): the full model trained and tested on windows of T = 5, 7, 9 frames
# (T = 11 is the ablation's `full` cells), from the same stage-1 weights, 2 seeds (the paper's Tables 6-7 compare lengths, not seeds).
name: evidence_seq_len
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0]
grid:
  data.init_args.seq_len: [5, 7, 9]
  seed_everything: [0, 1]
labels:
  data.init_args.seq_len: T
  seed_everything: seed
test: true
