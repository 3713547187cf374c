# The paper's TUM RGB-D model (conf/tum_paper.yaml): the full network at width 1, memory of 11 slots,
# theta_rot 0.01 rad, theta_trans 0.01 m, the paper's loss (k = 1: `rotation_weight` left at the paper's
# values), lr 1e-4 halved every 60,000 iterations (the KITTI recipe's optimiser).
class_path: dvo.lit.vo_module.VOModule
init_args:
  network:
    class_path: dvo.model.network.AdaptiveMemoryVO
    init_args:
      mode: full
      width: 1.0
      memory_size: 11
      theta_rot: 0.01
      theta_trans: 0.01
  loss: paper  # the paper's L_local + L_global (docs/model.md, "Losses")
  lr: 1.0e-4
  decay_every: 60000
