"""The torch-free core of trajectory evaluation: numpy only, no torch, kornia or matplotlib.

`dvo evaluate` runs on it alone (it starts in a fraction of the time torch takes to import), and the
torchmetrics classes of `dvo.metrics` wrap it for training, so every formula exists once:

* `trajectory`: the `Trajectory` container and the KITTI / TUM file readers;
* `association`: TUM timestamp association (`associate.py`);
* `poses`: the few SO(3)/SE(3) operations the metrics need (trace angle, rotation vector, quaternions);
* `align`: Umeyama alignment (`none`, `se3`, `sim3`, `scale`) and when it is undefined;
* `kitti`: KITTI devkit drift `t_rel` / `r_rel`, per length and per speed;
* `ate`, `tum`: ATE and the TUM relative pose error over a fixed time delta;
* `motion`: per-frame speed and yaw-rate correlations with the truth;
* `stats`: RMSE, Pearson correlation, plain average over sequences.

Modules here import nothing of the project outside `dvo.core` and `dvo.errors`, and the package
imports none of its modules, so each costs only what it uses.
"""
