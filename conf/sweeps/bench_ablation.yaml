# The paper's ablation (Table 4) on the synthetic benchmark: 11-frame windows, same budget and seed.
name: bench_ablation
configs: [conf/bench_synthetic.yaml]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
labels:
  model.init_args.network.init_args.mode: ""
test: true
