# Hyperparameter search on the demo preset: learning rate and memory thresholds.
name: demo_tune
configs: [conf/demo.yaml]
args: [--trainer.max_steps, "300"]
metric: val/t_rel
direction: minimize
space:
  model.init_args.lr: {type: float, low: 1.0e-5, high: 1.0e-3, log: true}
  model.init_args.network.init_args.theta_trans: {type: float, low: 0.1, high: 2.0}
  model.init_args.network.init_args.memory_rule: {type: categorical, choices: [or, and]}
