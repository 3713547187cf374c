# Ablation overlay: the full model (temporal and spatial attention). Use after a preset: --config conf/overlays/full.yaml
model:
  init_args:
    network:
      init_args:
        mode: full
