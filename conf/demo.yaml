# The demo recipe, stage 2 (`make demo` runs both stages; docs/training.md, "Staged training"): the paper's
# full network (Tracking, Remembering, Refining) on 11-frame windows, started from the weights of stage 1
# (`conf/stages/demo_pairs.yaml`, Tracking trained on random pairs): `make demo` passes
# `--model.init_args.init_from runs/demo-pairs`; without it this preset trains from scratch. Synthetic
# KITTI-layout data (40 training and 4 test sequences of 200 frames, car-like motion, 64x192), width 1/8, CPU.
# Refining predicts a correction of the composed Tracking poses (`refining_output: residual`; the paper's
# form predicts P_{0,t} itself: docs/model.md, "Refining and its two open choices"). The standardised loss with
# three equal terms (Tracking's relative poses, Refining's absolute poses, the relative poses implied by
# consecutive Refining poses); the pretrained tensors learn at 0.3 x lr.
# Memory: thresholds scaled to the synthetic car's motion (the paper's would store nearly every state), so
# that Remembering keeps about half of them, in 5 slots (docs/model.md, "A memory that selects").
# Real footage (study/real-footage/README.md): the encoder normalises each frame's local contrast
# (`input_norm: local`, all three stages) and the augmentation adds gamma and sensor noise; on the real
# KITTI 06 sample they took the speed error from x1.21 to x1.09 and its spread from 25 % to 12 %.
seed_everything: 0
trainer: trainer/cpu_demo.yaml
model:
  base: model/demo.yaml
  init_args:
    network: {init_args: {input_norm: local}}
    augmentation: {init_args: {gamma: 0.7, noise: 0.03}}
data: data/synthetic_kitti.yaml
monitor: val/t_rel
save_every_n_steps: 200
