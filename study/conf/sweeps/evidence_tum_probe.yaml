# A controlled probe of the TUM layout's stage 1 (study/notebook.md, "TUM layout"): at 10 Hz (`frame_step: 3`)
# and 1,500 steps the network reads the turns (validation yaw-rate correlation 0.95) but not the speed (0.45),
# and the translational RPE of the stage-2 cells is 0.81 of the untrained network's. One change at a time
# against that run: twice the steps at 10 Hz, and the same at 5 Hz (`frame_step: 6`: twice the image motion).
name: evidence_tum_probe
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  data.init_args.frame_step: [3, 6]
  trainer.max_steps: [3000]
labels:
  data.init_args.frame_step: step
  trainer.max_steps: n
test: false
