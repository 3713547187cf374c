# The TUM-layout network, stage 2 (conf/tum_synthetic.yaml): conf/model/demo.yaml with the memory thresholds of
# hand-held motion at 30 Hz (0.03 rad or 0.05 m since the last stored view); everything else as the demo's.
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
      theta_trans: 0.05
  init_from: null  # dvo demo: stage 1 of the TUM presets (conf/tum_synthetic.yaml)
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
