# The sequence-length study on the synthetic TUM-layout benchmark: the full model with 5, 7, 9 frames,
# seed 0 (the 11-frame cell is bench_ablation_tum-full-seed0).
name: bench_seq_len_tum
configs: [conf/bench_synthetic.yaml, conf/overlays/bench_tum.yaml]
grid:
  data.init_args.seq_len: [5, 7, 9]
  seed_everything: [0]
labels:
  data.init_args.seq_len: T
  seed_everything: seed
test: true
