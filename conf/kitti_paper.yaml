# The paper's KITTI recipe (Section 4.1): sequences 00 02 08 09 for training, 03 04 05 06 07 10 for
# testing, left colour camera resized to 1280x384, 11-frame windows, memory of 11 slots, k = 100,
# theta_rot 0.005 rad, theta_trans 0.6 m, Adam (0.9, 0.99), weight decay 4e-4, batch 4,
# lr 1e-4 halved every 60,000 iterations, 150,000 iterations.
# The encoder starts from FlowNetS weights pretrained on FlyingChairs (conf/chairs_pretrain.yaml, or a
# FlowNetPytorch checkpoint): set model.init_args.network.init_args.encoder_weights.
seed_everything: 0
trainer:
  base: trainer/paper.yaml
  precision: 32-true
model: model/kitti_paper.yaml
data: data/kitti.yaml
monitor: val/t_rel
save_every_n_steps: 1000
