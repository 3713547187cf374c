# The paper's KITTI model (conf/kitti_paper.yaml, Section 4.1): the full network at width 1, memory of 11
# slots, theta_rot 0.005 rad, theta_trans 0.6 m, k = 100, Adam (0.9, 0.99), weight decay 4e-4, lr 1e-4
# halved every 60,000 iterations. `encoder_weights`: FlowNetS weights pretrained on FlyingChairs.
class_path: dvo.lit.vo_module.VOModule
init_args:
  network:
    class_path: dvo.model.network.AdaptiveMemoryVO
    init_args:
      mode: full
      width: 1.0
      memory_size: 11
      theta_rot: 0.005
      theta_trans: 0.6
      encoder_weights: null
  loss: paper  # the paper's L_local + L_global (docs/model.md, "Losses")
  rotation_weight: {kitti: 100.0, tum: 1.0}
  lr: 1.0e-4
  betas: [0.9, 0.99]
  weight_decay: 4.0e-4
  decay_every: 60000
  decay: 0.5
  augmentation:
    class_path: dvo.data.augment.Augmentation
    init_args: {flip_p: 0.0, reverse_p: 0.0, jitter: true}
