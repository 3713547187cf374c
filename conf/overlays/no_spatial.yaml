# Ablation overlay: no spatial (channel) attention (beta = 1). Use after a preset: --config conf/overlays/no_spatial.yaml
model:
  init_args:
    network:
      init_args:
        mode: no_spatial
