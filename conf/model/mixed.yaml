# KITTI and TUM in one run (conf/mixed.yaml): the full network at width 1 with the KITTI thresholds, the TUM
# ones in `memory_thresholds`, each sample's rotation weight k by its dataset.
class_path: dvo.lit.vo_module.VOModule
init_args:
  network:
    class_path: dvo.model.network.AdaptiveMemoryVO
    init_args: {mode: full, width: 1.0, theta_rot: 0.005, theta_trans: 0.6}
  loss: paper  # the paper's L_local + L_global (docs/model.md, "Losses")
  rotation_weight: {kitti: 100.0, tum: 1.0}
  memory_thresholds: {tum: [0.01, 0.01]}  # [theta_rot rad, theta_trans m], the paper's TUM values
