# The paper's TUM RGB-D recipe: k = 1, theta_rot 0.01 rad, theta_trans 0.01 m, 11-frame windows, and
# the optimiser of the KITTI recipe. The 10 test sequences are the paper's; the 19 training
# sequences of the paper are not published, so dvo.data.tum.TUM_TRAIN lists 19 other public sequences
# with ground truth (docs/training.md). Image size: the paper does not say; 384x512 keeps 4:3.
seed_everything: 0
trainer: trainer/paper.yaml
model: model/tum_paper.yaml
data: data/tum.yaml
monitor: val/rpe_trans
save_every_n_steps: 1000
