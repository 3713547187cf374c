# The paper's KITTI split (conf/kitti_paper.yaml): sequences 00 02 08 09 for training, 03 04 05 06 07 10 for
# validation and testing, the left colour camera resized to 1280x384, 11-frame windows, 4 a batch.
class_path: dvo.data.datamodules.KittiDataModule
init_args:
  root: data/kitti
  camera: image_2
  train_sequences: ["00", "02", "08", "09"]
  val_sequences: ["03", "04", "05", "06", "07", "10"]
  test_sequences: ["03", "04", "05", "06", "07", "10"]
  image_size: [384, 1280]
  seq_len: 11
  stride: 1
  batch_size: 4
  num_workers: 4
