# A controlled probe of the TUM layout's stage 1 in furnished rooms at 256x384 (study/notebook.md, "TUM layout"):
# at 128x192 the head pooled into a 2x3 grid gained about one spread over global pooling (-0.020 m/s, 3 seeds),
# and the frames at 256x384 more (seed 0: -0.053). One change against evidence_tum_probe_furnished_frames256
# (seeds 0, 1, 2): `head_grid: [2, 3]` (conv6's 4x6 map at 256x384 averaged into 2x3 cells, flattened), the same
# data, steps and seeds.
name: evidence_tum_probe_furnished_frames256_grid
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --model.init_args.network.init_args.head_grid, "[2, 3]",
       --data.init_args.image_size, "[256, 384]", --data.init_args.render_step, "3", --data.init_args.frame_step, "1",
       --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
