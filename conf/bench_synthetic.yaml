# The project's evidence (docs/results.md): a synthetic benchmark sized for a 2-core CPU.
# KITTI-layout sequences (car-like motion, 10 Hz) and TUM-layout sequences (hand-held 6-DoF motion at
# 30 Hz with abrupt jumps and a texture-less stretch in each), mixed in one run; 20 training and 2 test
# sequences of each, 200 frames a sequence (many short sequences: with 4 long ones the network
# memorised them and predicted the mean speed, docs/results.md). Small width and image size, a fixed
# step budget. Each dataset's memory thresholds and rotation weight are the paper's.
# Sweeps: conf/sweeps/bench_ablation.yaml and conf/sweeps/bench_seq_len.yaml (3 seeds each).
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 2500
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
        theta_rot: 0.005
        theta_trans: 0.6
    rotation_weight: {kitti: 100.0, tum: 1.0}
    memory_thresholds: {tum: [0.01, 0.01]}  # kitti: the network's theta_rot, theta_trans
    lr: 1.0e-3
    decay_every: 1000  # the paper's step schedule (halve the rate), compressed to the budget
    decay: 0.5
    augmentation:
      class_path: dvo.data.augment.Augmentation
      init_args: {flip_p: 0.0, jitter: true}
data:
  class_path: dvo.data.datamodules.MixedDataModule
  init_args:
    image_size: [64, 192]
    components:
      kitti:
        kind: synthetic
        root: data/synthetic
        layout: kitti
        motion: car
        sequences: 22
        frames: 200
        seed: 0
        val_count: 2
      tum:
        kind: synthetic
        root: data/synthetic
        layout: tum
        motion: handheld
        sequences: 22
        frames: 200
        seed: 1
        textureless_fraction: 0.3
        val_count: 2
    weights: {kitti: 0.5, tum: 0.5}
    seed: 0
    seq_len: 11
    stride: 2
    batch_size: 4
    num_workers: 0
monitor: val/t_rel
save_every_n_steps: 200
