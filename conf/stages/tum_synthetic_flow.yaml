# Stage 0 of the TUM-layout network (weights/tum-synthetic.ckpt, `dvo demo` with the TUM presets, weights/README.md):
# FlowNetS (width 1/8, batch norm) learns the exact optical flow of 2,000 rendered pairs of furnished rooms seen
# hand-held (seed 120: no room of the VO data), 96x128, as conf/stages/demo_flow.yaml does for the car.
seed_everything: 0
trainer:
  base: ../trainer/cpu_demo.yaml
  max_steps: 1500
  val_check_interval: 750
  log_every_n_steps: 50
model: ../model/demo_flow.yaml
data:
  base: ../data/synthetic_flow.yaml
  init_args:
    image_size: [96, 128]
    seed: 120
    motion: handheld-turns
monitor: val/epe
save_every_n_steps: 500
