# Ablation overlay: no temporal attention (alpha uniform over the filled slots). Use after a preset: --config conf/overlays/no_temporal.yaml
model:
  init_args:
    network:
      init_args:
        mode: no_temporal
