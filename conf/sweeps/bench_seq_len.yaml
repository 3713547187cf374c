# The paper's sequence-length study (Tables 6-7) on the synthetic KITTI-layout benchmark: the full model
# with 5, 7, 9 frames, seeds 0 and 1; the 11-frame cells are bench_ablation-full-seed0/1 (the same
# configuration and seeds), which `dvo report runs/bench_ablation runs/bench_seq_len` puts in one report.
name: bench_seq_len
configs: [conf/bench_synthetic.yaml]
grid:
  data.init_args.seq_len: [5, 7, 9]
  seed_everything: [0, 1]
labels:
  data.init_args.seq_len: T
  seed_everything: seed
test: true
