# Stage 1 of the demo recipe (docs/training.md, "Staged training"): Tracking alone on random pairs.
# Windows of T = 2 frames (one pair each) shuffled over all training sequences, 32 pairs a batch: the
# gradient of each step averages many unrelated motions, where 4 windows of 10 consecutive pairs average
# a few nearly equal ones. The standardised loss, FlowNetS-BN encoder (from stage 0,
# `conf/stages/demo_flow.yaml`, when `make demo` runs it), batch-normalised heads, AdamW with warm-up and
# cosine decay; 1,500 steps, validation every 500.
# Stage 2 (`conf/demo.yaml`) starts the full network from this run's weights (`init_from`).
# Real footage (study/real-footage/README.md): the encoder normalises each frame's local contrast
# (`input_norm: local`, as stages 0 and 2) and the augmentation adds gamma and sensor noise; on the real
# KITTI 06 sample they took the speed error from x1.21 to x1.09 and its spread from 25 % to 12 %.
seed_everything: 0
trainer:
  base: ../trainer/cpu_demo.yaml
  max_steps: 1500
  val_check_interval: 500
  log_every_n_steps: 20
model:
  base: ../model/demo_pairs.yaml
  init_args:
    network: {init_args: {input_norm: local}}
    augmentation: {init_args: {gamma: 0.7, noise: 0.03}}
data:
  base: ../data/synthetic_kitti.yaml
  init_args:
    seq_len: 2
    stride: 1
    batch_size: 32
monitor: val/t_rel
save_every_n_steps: 500
