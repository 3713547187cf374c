# KITTI and TUM in one run: windows drawn by dataset weight, each sample carries its dataset so the
# loss uses its rotation weight k (KITTI 100, TUM 1) and the memory its thresholds (the network's for
# KITTI, `memory_thresholds` for TUM), in training and evaluation. Validation reports t_rel/r_rel on the
# KITTI sequences and RPE on the TUM ones.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  max_steps: 150000
  val_check_interval: 5000
  check_val_every_n_epoch: null
  log_every_n_steps: 50
  num_sanity_val_steps: 0
model:
  class_path: dvo.lit.vo_module.VOModule
  init_args:
    network:
      class_path: dvo.model.network.AdaptiveMemoryVO
      init_args: {mode: full, width: 1.0, theta_rot: 0.005, theta_trans: 0.6}
    loss: paper  # the paper's L_local + L_global (docs/model.md, "Losses")
    rotation_weight: {kitti: 100.0, tum: 1.0}
    memory_thresholds: {tum: [0.01, 0.01]}  # [theta_rot rad, theta_trans m], the paper's TUM values
data:
  class_path: dvo.data.datamodules.MixedDataModule
  init_args:
    image_size: [192, 640]
    components:
      kitti: {kind: kitti, root: data/kitti}
      tum: {kind: tum, root: data/tum}
    weights: {kitti: 0.7, tum: 0.3}
    seq_len: 11
    batch_size: 4
    num_workers: 4
monitor: val/t_rel
save_every_n_steps: 1000
