# Stage 1 of the demo recipe (docs/training.md, "Staged training"): Tracking alone on random pairs.
# Windows of T = 2 frames (one pair each) shuffled over all training sequences, 32 pairs a batch: the
# gradient of each step averages many unrelated motions, where 4 windows of 10 consecutive pairs average
# a few nearly equal ones. The standardised loss, FlowNetS-BN encoder (from stage 0,
# `conf/stages/demo_flow.yaml`, when `make demo` runs it), batch-normalised heads, AdamW with warm-up and
# cosine decay.
# Stage 2 (`conf/demo.yaml`) starts the full network from this run's weights (`init_from`).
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
model:
  class_path: dvo.lit.vo_module.VOModule
  init_args:
    network:
      class_path: dvo.model.network.AdaptiveMemoryVO
      init_args:
        mode: tracking
        width: 0.125
        batch_norm: true
        head_norm: batch
    loss: standardized  # generalised better to unseen seeds than the paper's (docs/model.md, "Losses")
    loss_weights: {local: 1.0, global: 0.0, implied: 0.0}
    optimizer: adamw
    lr: 1.0e-3
    weight_decay: 1.0e-4
    schedule: cosine
    warmup_steps: 100
    min_lr_ratio: 0.05
    augmentation:
      class_path: dvo.data.augment.Augmentation
      init_args:
        flip_p: 0.5
        jitter: true
data:
  class_path: dvo.data.datamodules.SyntheticDataModule
  init_args:
    root: data/synthetic
    layout: kitti
    motion: car
    sequences: 44
    frames: 200
    image_size: [64, 192]
    seed: 0
    val_count: 4
    seq_len: 2
    stride: 1
    batch_size: 32
    num_workers: 0
monitor: val/t_rel
save_every_n_steps: 500
