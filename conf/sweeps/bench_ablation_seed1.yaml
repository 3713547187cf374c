# The ablation of conf/sweeps/bench_ablation.yaml with a second seed (network initialisation, window
# order, augmentation); the data are the same.
name: bench_ablation_seed1
configs: [conf/bench_synthetic.yaml]
args: [--seed_everything, "1"]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
labels:
  model.init_args.network.init_args.mode: ""
test: true
