# The paper's KITTI recipe (Section 4.1): sequences 00 02 08 09 for training, 03 04 05 06 07 10 for
# testing, left colour camera resized to 1280x384, 11-frame windows, memory of 11 slots, k = 100,
# theta_rot 0.005 rad, theta_trans 0.6 m, Adam (0.9, 0.99), weight decay 4e-4, batch 4,
# lr 1e-4 halved every 60,000 iterations, 150,000 iterations.
# The encoder starts from FlowNetS weights pretrained on FlyingChairs (conf/chairs_pretrain.yaml, or a
# FlowNetPytorch checkpoint): set model.init_args.network.init_args.encoder_weights.
seed_everything: 0
trainer:
  accelerator: auto
  devices: 1
  max_steps: 150000
  val_check_interval: 5000
  check_val_every_n_epoch: null
  log_every_n_steps: 50
  num_sanity_val_steps: 0
  precision: 32-true
model:
  class_path: dvo.lit.vo_module.VOModule
  init_args:
    network:
      class_path: dvo.model.network.AdaptiveMemoryVO
      init_args:
        mode: full
        width: 1.0
        memory_size: 11
        theta_rot: 0.005
        theta_trans: 0.6
        encoder_weights: null
    loss: paper  # the paper's L_local + L_global (docs/model.md, "Losses")
    rotation_weight: {kitti: 100.0, tum: 1.0}
    lr: 1.0e-4
    betas: [0.9, 0.99]
    weight_decay: 4.0e-4
    decay_every: 60000
    decay: 0.5
    augmentation:
      class_path: dvo.data.augment.Augmentation
      init_args: {flip_p: 0.0, reverse_p: 0.0, jitter: true}
data:
  class_path: dvo.data.datamodules.KittiDataModule
  init_args:
    root: data/kitti
    camera: image_2
    train_sequences: ["00", "02", "08", "09"]
    val_sequences: ["03", "04", "05", "06", "07", "10"]
    test_sequences: ["03", "04", "05", "06", "07", "10"]
    image_size: [384, 1280]
    seq_len: 11
    stride: 1
    batch_size: 4
    num_workers: 4
monitor: val/t_rel
save_every_n_steps: 1000
