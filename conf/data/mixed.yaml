# KITTI and TUM in one run (conf/mixed.yaml): windows drawn by dataset weight (KITTI 0.7, TUM 0.3) at
# 192x640, 11 frames, 4 a batch.
class_path: dvo.data.datamodules.MixedDataModule
init_args:
  image_size: [192, 640]
  components:
    kitti: {kind: kitti, root: data/kitti}
    tum: {kind: tum, root: data/tum}
  weights: {kitti: 0.7, tum: 0.3}
  seq_len: 11
  batch_size: 4
  num_workers: 4
