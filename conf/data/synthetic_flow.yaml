# Stage 0 of the demo recipe (conf/stages/demo_flow.yaml): 2,000 rendered pairs of the car scenes with their
# exact optical flow, seed 100 (no scene of the VO data), 64x192, 16 a batch.
class_path: dvo.data.datamodules.SyntheticFlowDataModule
init_args:
  root: data/synthetic
  pairs: 2000
  image_size: [64, 192]
  seed: 100
  motion: car
  batch_size: 16
  num_workers: 0
