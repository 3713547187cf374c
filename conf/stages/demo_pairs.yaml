# Stage 1 of the demo recipe (docs/training.md, "Staged training"): Tracking alone on random pairs.
# Windows of T = 2 frames (one pair each) shuffled over all training sequences, 32 pairs a batch: the
# gradient of each step averages many unrelated motions, where 4 windows of 10 consecutive pairs average
# a few nearly equal ones. The standardised loss, FlowNetS-BN encoder (from stage 0,
# `conf/stages/demo_flow.yaml`, when `make demo` runs it), batch-normalised heads, AdamW with warm-up and
# cosine decay.
# Stage 2 (`conf/demo.yaml`) starts the full network from this run's weights (`init_from`).
seed_everything: 0
# The trainer is conf/trainer/cpu_demo.yaml's with 1,500 steps, validation every 500, a log line every 20, and
# the data conf/data/synthetic_kitti.yaml's with windows of 2 frames at stride 1, 32 a batch: written out,
# since a preset cannot name a part and change a key of it.
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 1500
  val_check_interval: 500
  check_val_every_n_epoch: null
  log_every_n_steps: 20
  num_sanity_val_steps: 0
  deterministic: true
model: ../model/demo_pairs.yaml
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
