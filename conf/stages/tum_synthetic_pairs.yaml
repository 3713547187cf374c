# Stage 1 of the TUM-layout network: Tracking alone on random pairs of the rendered hand-held footage
# (conf/data/synthetic_tum.yaml with windows of 2 frames, 32 a batch), from stage 0's encoder; the demo's
# stage-1 model (conf/model/demo_pairs.yaml) and trainer (conf/stages/demo_pairs.yaml).
seed_everything: 0
trainer:
  base: ../trainer/cpu_demo.yaml
  max_steps: 1500
  val_check_interval: 500
  log_every_n_steps: 20
model: ../model/demo_pairs.yaml
data:
  base: ../data/synthetic_tum.yaml
  init_args:
    seq_len: 2
    stride: 1
    batch_size: 32
monitor: val/rpe_trans
save_every_n_steps: 500
