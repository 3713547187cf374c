# FlyingChairs (conf/chairs_pretrain.yaml), 8 pairs a batch.
class_path: dvo.data.datamodules.ChairsDataModule
init_args:
  root: data/chairs/FlyingChairs_release
  batch_size: 8
  num_workers: 4
