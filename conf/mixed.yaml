# KITTI and TUM in one run: windows drawn by dataset weight, each sample carries its dataset so the
# loss uses its rotation weight k (KITTI 100, TUM 1) and the memory its thresholds (the network's for
# KITTI, `memory_thresholds` for TUM), in training and evaluation. Validation reports t_rel/r_rel on the
# KITTI sequences and RPE on the TUM ones.
seed_everything: 0
trainer: trainer/paper.yaml
model: model/mixed.yaml
data: data/mixed.yaml
monitor: val/t_rel
save_every_n_steps: 1000
