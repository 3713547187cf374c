# Ablation overlay: Tracking only (no memory, no Refining). Use after a preset: --config conf/overlays/tracking.yaml
model:
  init_args:
    network:
      init_args:
        mode: tracking
