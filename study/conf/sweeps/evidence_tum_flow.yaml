# Stage 0 for the TUM layout (study/notebook.md, "TUM layout"): FlowNetS on 2,000 rendered flow pairs of the
# furnished hand-held rooms (48 boxes) at 128x192, 3 frames apart (10 Hz, the stage-1 frame rate), seed 100 (no
# room of the VO data), instead of the car scenes at 64x192 of evidence_flow. The same preset otherwise.
name: evidence_tum_flow
configs: [conf/stages/demo_flow.yaml]
args: [--data.init_args.motion, handheld, --data.init_args.image_size, "[128, 192]", --data.init_args.gap, "3",
       --data.init_args.room_objects, "48"]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: false
