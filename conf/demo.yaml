# The demo preset: synthetic KITTI-layout data, tiny network, CPU, a few minutes on 2 cores.
# `make demo` trains it; `dvo fit --config conf/demo.yaml` runs it alone.
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 1200
  val_check_interval: 400
  check_val_every_n_epoch: null
  log_every_n_steps: 10
  num_sanity_val_steps: 0
  deterministic: true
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
    lr: 1.0e-3
    augmentation:
      class_path: dvo.data.augment.Augmentation
      init_args:
        flip_p: 0.0
        jitter: true
data:
  class_path: dvo.data.datamodules.SyntheticDataModule
  init_args:
    root: data/synthetic
    layout: kitti
    motion: car
    sequences: 22  # 20 short training sequences: with a few long ones the network memorises them
    frames: 200
    image_size: [64, 192]
    seed: 0
    val_count: 2
    seq_len: 11
    stride: 2
    batch_size: 4
    num_workers: 0
