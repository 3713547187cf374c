# The ablation on the synthetic TUM-layout benchmark (the paper's Table 4 is on TUM): 11-frame windows,
# seed 0 (the budget of the whole benchmark, docs/results.md).
name: bench_ablation_tum
configs: [conf/bench_synthetic.yaml, conf/overlays/bench_tum.yaml]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
  seed_everything: [0]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
