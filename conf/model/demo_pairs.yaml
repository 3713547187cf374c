# Stage 1 of the demo recipe (conf/stages/demo_pairs.yaml): Tracking alone at width 1/8, FlowNetS-BN encoder
# (`encoder_weights`: stage 0's run), batch-normalised heads, the standardised loss on the relative poses
# only, AdamW with warm-up and cosine decay, flips.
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
