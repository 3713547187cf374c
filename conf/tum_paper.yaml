# The paper's TUM RGB-D recipe: k = 1, theta_rot 0.01 rad, theta_trans 0.01 m, 11-frame windows, and
# the optimiser of the KITTI recipe. The 10 test sequences are the paper's; the 19 training
# sequences of the paper are not published, so dvo.data.tum.TUM_TRAIN lists 19 other public sequences
# with ground truth (docs/training.md). Image size: the paper does not say; 384x512 keeps 4:3.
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
      init_args:
        mode: full
        width: 1.0
        memory_size: 11
        theta_rot: 0.01
        theta_trans: 0.01
    loss: paper  # the paper's L_local + L_global (docs/model.md, "Losses")
    lr: 1.0e-4
    decay_every: 60000
data:
  class_path: dvo.data.datamodules.TumDataModule
  init_args:
    root: data/tum
    image_size: [384, 512]
    seq_len: 11
    batch_size: 4
    num_workers: 4
monitor: val/rpe_trans
save_every_n_steps: 1000
