# Stage 2 of the demo recipe (conf/demo.yaml): the full network at width 1/8 with batch-normalised encoder
# and heads, residual Refining, memory thresholds scaled to the synthetic car, the standardised loss with
# three equal terms, AdamW with warm-up and cosine decay, flips.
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
