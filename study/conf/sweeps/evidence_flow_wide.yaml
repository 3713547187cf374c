# Stage 0 of the width probe (study/notebook.md, "TUM layout"): evidence_flow's FlowNetS at width 1/4 instead of
# 1/8 (twice the channels of every layer), the same 2,000 car-scene flow pairs and preset, so that the stage 1 of
# evidence_tum_probe_furnished_width can load an encoder of its width.
name: evidence_flow_wide
configs: [conf/stages/demo_flow.yaml]
args: [--model.init_args.network.init_args.width, "0.25"]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: false
