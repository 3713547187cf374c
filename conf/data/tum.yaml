# TUM RGB-D (conf/tum_paper.yaml): the default sequences of dvo.data.tum (the paper's 10 test sequences, 19
# other public ones for training) at 384x512, 11-frame windows, 4 a batch.
class_path: dvo.data.datamodules.TumDataModule
init_args:
  root: data/tum
  image_size: [384, 512]
  seq_len: 11
  batch_size: 4
  num_workers: 4
