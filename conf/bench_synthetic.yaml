# The project's evidence (docs/results.md): a synthetic benchmark sized for a 2-core CPU.
# This file trains on the KITTI-layout sequences (car-like motion, 10 Hz, street scenes);
# `conf/overlays/bench_tum.yaml` after it switches to the TUM-layout ones (hand-held 6-DoF motion at
# 30 Hz with abrupt jumps and a texture-less stretch in each, room scenes). One network per layout, as
# the paper trains one per dataset (a first version mixed both in one run: it learned neither speed,
# docs/results.md). 20 training and 2 test sequences of 200 frames each (with 4 long training
# sequences the network memorised them). Small width and image size, a fixed step budget; each
# dataset's rotation weight and memory thresholds are the paper's.
# Sweeps: conf/sweeps/bench_{ablation,seq_len}{,_tum}.yaml.
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 1500
  val_check_interval: 500
  check_val_every_n_epoch: null
  log_every_n_steps: 20
  num_sanity_val_steps: 0
  deterministic: true
  enable_progress_bar: false
model:
  class_path: dvo.lit.vo_module.VOModule
  init_args:
    network:
      class_path: dvo.model.network.AdaptiveMemoryVO
      init_args:
        mode: full
        width: 0.125
        memory_size: 11
        theta_rot: 0.005  # KITTI's
        theta_trans: 0.6
        head_norm: layer  # as the first benchmark ran
    loss: paper  # the first benchmark's recipe (docs/results.md), kept to reproduce it
    rotation_weight: {kitti: 100.0, tum: 1.0}
    memory_thresholds: {tum: [0.01, 0.01]}  # [theta_rot rad, theta_trans m], the paper's TUM values
    lr: 1.0e-3
    augmentation:
      class_path: dvo.data.augment.Augmentation
      init_args: {flip_p: 0.0, jitter: true}
data:
  class_path: dvo.data.datamodules.SyntheticDataModule
  init_args:
    root: data/synthetic
    layout: kitti
    motion: car
    sequences: 22
    frames: 200
    seed: 0
    val_count: 2
    image_size: [64, 192]
    seq_len: 11
    stride: 2
    batch_size: 4
    num_workers: 0
monitor: val/t_rel
save_every_n_steps: 250
