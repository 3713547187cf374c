# The paper's sequence-length study (Tables 6-7) on the synthetic benchmark: the full model with 5, 7, 9
# frames; the 11-frame cell is bench_ablation-full (the same configuration and seed), which
# `dvo report runs/bench_ablation runs/bench_seq_len` puts in the same table.
name: bench_seq_len
configs: [conf/bench_synthetic.yaml]
grid:
  data.init_args.seq_len: [5, 7, 9]
labels:
  data.init_args.seq_len: T
test: true
