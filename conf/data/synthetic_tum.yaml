# The TUM-layout network's data (conf/tum_synthetic.yaml, stage 2): rendered hand-held footage in the TUM layout,
# the Kinect camera (fx = 0.82 W), 4:3 frames at 96x128, 30 Hz, furnished rooms (48 boxes), the pace and reach of
# the motion drawn per sequence (`handheld-turns`: turns of 42-170 deg/s, 0.05-0.4 m/s of translation; the quick
# turns of TUM's fr1 sequences, study/real-footage/README.md).
# 40 training and 4 validation sequences of 300 frames from seed 20, 11-frame windows at stride 2, 8 a batch.
# Stage 1 (conf/stages/tum_synthetic_pairs.yaml) names it as its `base` with windows of 2 frames, 32 a batch.
class_path: dvo.data.datamodules.SyntheticDataModule
init_args:
  root: data/synthetic
  layout: tum
  motion: handheld-turns
  sequences: 44
  frames: 300
  image_size: [96, 128]
  seed: 20
  val_count: 4
  room_objects: 48
  seq_len: 11
  stride: 2
  batch_size: 8
  num_workers: 0
