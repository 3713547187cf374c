# A controlled probe of the TUM layout's stage 1 in furnished rooms (study/notebook.md, "TUM layout"): with 48
# boxes a room the network reads the sideways translation better (training-sequence correlation of tx 0.23 ->
# 0.53) but not the vertical one (ty 0.02): a 64x192 frame spans 23 deg vertically, so up-down translation and
# pitch move it alike. One change against evidence_tum_probe_clutter: frames of 128x192 (42 deg vertically,
# the same horizontal view), the same 1,500 steps; tested on the furnished test paths at that size.
name: evidence_tum_probe_furnished_size
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  data.init_args.image_size: [[128, 192]]
labels:
  data.init_args.image_size: size
test: true
