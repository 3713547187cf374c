# The paper's ablation (Table 4) on the synthetic KITTI-layout benchmark: 11-frame windows, the same
# budget, 3 seeds (network initialisation, window order, augmentation; the data are the same).
name: bench_ablation
configs: [conf/bench_synthetic.yaml]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
