# FlowNetS pretraining of the encoder on FlyingChairs (multi-scale EPE, FlowNet's scale weights).
# A VO run then loads the encoder with
#   --model.init_args.network.init_args.encoder_weights runs/<this run>/checkpoints/last.ckpt
seed_everything: 0
trainer:  # conf/trainer/paper.yaml with 300,000 iterations (a preset cannot name a part and change a key of it)
  accelerator: auto
  devices: 1
  max_steps: 300000
  val_check_interval: 5000
  check_val_every_n_epoch: null
  log_every_n_steps: 50
  num_sanity_val_steps: 0
model: model/chairs_pretrain.yaml
data: data/chairs.yaml
monitor: val/epe
save_every_n_steps: 1000
