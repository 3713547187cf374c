# The photometric probe, stage 2: conf/demo.yaml with gamma (0.5-2.0) and sensor noise (std up to 0.03) added
# to the training augmentation (dvo.data.augment); study/real-footage/README.md.
seed_everything: 0
trainer: ../../../conf/trainer/cpu_demo.yaml
model:
  base: ../../../conf/model/demo.yaml
  init_args:
    augmentation: {init_args: {gamma: 0.7, noise: 0.03}}
data: ../../../conf/data/synthetic_kitti.yaml
monitor: val/t_rel
save_every_n_steps: 200
