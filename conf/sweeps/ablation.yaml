# The paper's ablation (Table 4): tracking only, no temporal attention, no spatial attention, full.
name: ablation
configs: [conf/demo.yaml]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
labels:
  model.init_args.network.init_args.mode: ""
args: []
test: true
