# The demo's data (conf/demo.yaml, stage 2): synthetic KITTI layout, car-like motion, 40 training and 4
# validation sequences of 200 frames from seed 0 at 64x192 (rendered on first use), 11-frame windows at
# stride 2, 8 a batch. Stage 1 (conf/stages/demo_pairs.yaml) names it as its `base` with windows of 2 frames,
# 32 a batch.
class_path: dvo.data.datamodules.SyntheticDataModule
init_args:
  root: data/synthetic
  layout: kitti
  motion: car
  sequences: 44
  frames: 200
  image_size: [64, 192]
  seed: 0
  val_count: 4
  seq_len: 11
  stride: 2
  batch_size: 8
  num_workers: 0
