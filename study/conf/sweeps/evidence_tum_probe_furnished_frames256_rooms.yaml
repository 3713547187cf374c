# A probe of the TUM layout's stage 1 in furnished rooms at 256x384 (study/notebook.md, "TUM layout"): the
# 256x384 frames gained 0.046 m/s over 128x192 at 3,000 steps and 160 rooms; at 128x192, 6,000 steps gained
# 0.016 m/s and twice the rooms on top another 0.016 (one run each). Both levers together on the 256x384 frames:
# 320 training rooms (324 sequences, the first 164 those of evidence_tum_probe_furnished_frames256, from the
# same seed; validation on the last 4) and 6,000 steps (cosine over 6,000), the same paths, test set and stage-0
# encoder. About 100 min a cell on the 2-core CPU, two side by side, and 35 min rendering the 324 rooms.
name: evidence_tum_probe_furnished_frames256_rooms
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[256, 384]", --data.init_args.render_step, "3", --data.init_args.frame_step, "1",
       --trainer.max_steps, "6000", --data.init_args.sequences, "324"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
