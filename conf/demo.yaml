# The demo recipe, stage 2 (`make demo` runs both stages; docs/training.md, "Staged training"): the paper's
# full network (Tracking, Remembering, Refining) on 11-frame windows, started from the weights of stage 1
# (`conf/stages/demo_pairs.yaml`, Tracking trained on random pairs): `make demo` passes
# `--model.init_args.init_from runs/demo-pairs`; without it this preset trains from scratch. Synthetic
# KITTI-layout data (40 training and 4 test sequences of 200 frames, car-like motion, 64x192), width 1/8, CPU.
# Refining predicts a correction of the composed Tracking poses (`refining_output: residual`; predicting
# P_{0,t} itself, the paper's form, reached t_rel 21 % where this reached 8 %: docs/model.md). The
# standardised loss with three equal terms (Tracking's relative poses, Refining's absolute poses, the
# relative poses implied by consecutive Refining poses); the pretrained tensors learn at 0.3 x lr.
# Memory: thresholds scaled to the synthetic car (1.22 m per frame; the paper's 0.6 m would store 95 % of
# the states) so that Remembering keeps about half of them, in 5 slots (docs/model.md, "Remembering").
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 400
  val_check_interval: 200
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
        batch_norm: true
        head_norm: batch
        refining_output: residual
        memory_size: 5
        theta_rot: 0.03
        theta_trans: 2.5
    init_from: null  # make demo: runs/demo-pairs, stage 1 (docs/training.md, "Staged training")
    init_lr_scale: 0.3
    loss: standardized  # docs/model.md, "Losses"
    loss_weights: {local: 1.0, global: 1.0, implied: 1.0}
    optimizer: adamw
    lr: 1.0e-3
    weight_decay: 1.0e-4
    schedule: cosine
    warmup_steps: 50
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
    seq_len: 11
    stride: 2
    batch_size: 8
    num_workers: 0
monitor: val/t_rel
save_every_n_steps: 200
