# Stage 1 of the TUM-layout network: Tracking alone on random pairs of the rendered hand-held footage
# (conf/data/synthetic_tum.yaml with windows of 2 frames, 32 a batch), from stage 0's encoder; the demo's
# stage-1 model (conf/model/demo_pairs.yaml) with the memory thresholds of hand-held motion at 30 Hz.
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
model: ../model/demo_pairs.yaml
data:
  class_path: dvo.data.datamodules.SyntheticDataModule
  init_args:
    root: data/synthetic
    layout: tum
    motion: handheld-varied
    sequences: 44
    frames: 300
    image_size: [96, 128]
    seed: 20
    val_count: 4
    room_objects: 48
    seq_len: 2
    stride: 1
    batch_size: 32
    num_workers: 0
monitor: val/rpe_trans
save_every_n_steps: 500
