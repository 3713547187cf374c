# The photometric probe, stage 1: conf/stages/demo_pairs.yaml with gamma (0.5-2.0) and sensor noise (std up to
# 0.03) added to the training augmentation (dvo.data.augment); study/real-footage/README.md.
seed_everything: 0
trainer:
  base: ../../../conf/trainer/cpu_demo.yaml
  max_steps: 1500
  val_check_interval: 500
  log_every_n_steps: 20
model:
  base: ../../../conf/model/demo_pairs.yaml
  init_args:
    augmentation: {init_args: {gamma: 0.7, noise: 0.03}}
data:
  base: ../../../conf/data/synthetic_kitti.yaml
  init_args: {seq_len: 2, stride: 1, batch_size: 32}
monitor: val/t_rel
save_every_n_steps: 500
