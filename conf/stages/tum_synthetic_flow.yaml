# Stage 0 of the TUM-layout network (weights/tum-synthetic.ckpt, `dvo demo` with the TUM presets, weights/README.md):
# FlowNetS (width 1/8, batch norm) learns the exact optical flow of 2,000 rendered pairs of furnished rooms seen
# hand-held (seed 120: no room of the VO data), 96x128, as conf/stages/demo_flow.yaml does for the car.
seed_everything: 0
trainer:
  accelerator: cpu
  devices: 1
  max_steps: 1500
  val_check_interval: 750
  check_val_every_n_epoch: null
  log_every_n_steps: 50
  num_sanity_val_steps: 0
  deterministic: true
model: ../model/demo_flow.yaml
data:
  class_path: dvo.data.datamodules.SyntheticFlowDataModule
  init_args:
    root: data/synthetic
    pairs: 2000
    image_size: [96, 128]
    seed: 120
    motion: handheld-varied
    batch_size: 16
    num_workers: 0
monitor: val/epe
save_every_n_steps: 500
