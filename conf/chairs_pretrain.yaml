# FlowNetS pretraining of the encoder on FlyingChairs (multi-scale EPE, FlowNet's scale weights).
# A VO run then loads the encoder with
#   --model.init_args.network.init_args.encoder_weights runs/<this run>/checkpoints/last.ckpt
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  max_steps: 300000
  val_check_interval: 5000
  check_val_every_n_epoch: null
  log_every_n_steps: 50
  num_sanity_val_steps: 0
model:
  class_path: dvo.lit.flow_module.FlowModule
  init_args:
    network:
      class_path: dvo.model.flownet.FlowNetS
      init_args: {width: 1.0, batch_norm: false}
    lr: 1.0e-4
    betas: [0.9, 0.999]
    weight_decay: 4.0e-4
    decay_every: 100000
    decay: 0.5
data:
  class_path: dvo.data.datamodules.ChairsDataModule
  init_args:
    root: data/chairs/FlyingChairs_release
    batch_size: 8
    num_workers: 4
monitor: val/epe
save_every_n_steps: 1000
