# After conf/bench_synthetic.yaml: the TUM-layout half of the benchmark (hand-held motion at 30 Hz,
# abrupt jumps, 30 % of each sequence texture-less). Rotation weight k = 1 and the memory thresholds
# 0.01 rad / 0.01 m follow from the dataset name (`tum`) in the preset's per-dataset settings.
data:
  init_args:
    layout: tum
    motion: handheld
    seed: 1
    textureless_fraction: 0.3
monitor: val/rpe_trans
