# A controlled probe of the TUM layout's stage 1 (study/notebook.md, "TUM layout"): the stage-1 network does not
# read the translation even on its training sequences (speed correlation 0.23-0.70 there), and most hand-held
# views show one or two walls of the room, nearly planar, where a sideways translation and a turn move the
# image alike. One change against evidence_tum_pairs: rooms with 48 furniture boxes instead of 14 (the same
# camera paths: the poses are drawn before the scene), the same 1,500 steps; tested on the ablation's 6 test
# paths in rooms furnished alike.
name: evidence_tum_probe_clutter
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  data.init_args.room_objects: [48]
labels:
  data.init_args.room_objects: objects
test: true
