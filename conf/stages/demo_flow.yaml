# Stage 0 of the demo recipe (docs/training.md, "Staged training"): the paper's FlyingChairs step on data
# the renderer makes. FlowNetS (width 1/8, batch norm: the encoder of the later stages) learns exact optical
# flow on 2,000 rendered pairs of the car scenes (seed 100: no scene of the VO data), multi-scale EPE,
# 1,500 steps, validation every 750. Stage 1 (`conf/stages/demo_pairs.yaml`) loads its encoder
# (`encoder_weights`); measured, it then reads motion within 100-300 steps instead of 300-500 (docs/results.md).
# The encoder normalises each frame's local contrast (`input_norm: local`), as stages 1 and 2 do (real
# footage: study/real-footage/README.md).
seed_everything: 0
trainer:
  base: ../trainer/cpu_demo.yaml
  max_steps: 1500
  val_check_interval: 750
  log_every_n_steps: 50
model:
  base: ../model/demo_flow.yaml
  init_args:
    network: {init_args: {input_norm: local}}
data: ../data/synthetic_flow.yaml
monitor: val/epe
save_every_n_steps: 500
