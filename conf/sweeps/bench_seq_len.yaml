# The paper's sequence-length study (Tables 6-7) on the synthetic benchmark: the full model with 5-11 frames.
name: bench_seq_len
configs: [conf/bench_synthetic.yaml]
grid:
  data.init_args.seq_len: [5, 7, 9, 11]
labels:
  data.init_args.seq_len: T
test: true
