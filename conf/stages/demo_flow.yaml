# Stage 0 of the demo recipe (docs/training.md, "Staged training"): the paper's FlyingChairs step on data
# the renderer makes. FlowNetS (width 1/8, batch norm: the encoder of the later stages) learns exact optical
# flow on 2,000 rendered pairs of the car scenes (seed 100: no scene of the VO data), multi-scale EPE.
# Stage 1 (`conf/stages/demo_pairs.yaml`) loads its encoder (`encoder_weights`); measured, it then reads
# motion within 100-300 steps instead of 300-500 (docs/results.md).
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 1500
  val_check_interval: 750
  check_val_every_n_epoch: null
  log_every_n_steps: 50
  num_sanity_val_steps: 0
  deterministic: true
model:
  class_path: dvo.lit.flow_module.FlowModule
  init_args:
    network:
      class_path: dvo.model.flownet.FlowNetS
      init_args: {width: 0.125, batch_norm: true}
    lr: 1.0e-3
    betas: [0.9, 0.999]
    weight_decay: 4.0e-4
    decay_every: 100000
    decay: 0.5
data:
  class_path: dvo.data.datamodules.SyntheticFlowDataModule
  init_args:
    root: data/synthetic
    pairs: 2000
    image_size: [64, 192]
    seed: 100
    motion: car
    batch_size: 16
    num_workers: 0
monitor: val/epe
save_every_n_steps: 500
