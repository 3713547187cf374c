# A controlled probe of the TUM layout's stage 1 (study/notebook.md, "TUM layout"): the demo's 64x192 frames
# are 3:1, the TUM camera's 4:3, so the rendered hand-held views span 23 deg vertically against 63 deg
# across, and up-down translation is hard to tell from pitch. One change against evidence_tum_pairs: frames
# of 128x192 (1.5:1, 42 deg vertically; conv6 2x3), the same 1,500 steps at 10 Hz.
name: evidence_tum_probe_size
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  data.init_args.image_size: [[128, 192]]
labels:
  data.init_args.image_size: size
test: false
