# A controlled probe of the TUM layout's stage 1 in furnished rooms at 256x384 (study/notebook.md, "TUM layout"):
# at 3,000 steps the validation RPE of the 256x384 probe still fell in the last third of the cosine schedule
# (seed 0: 0.251, 0.240, 0.233 m/s at steps 2,000, 2,500, 3,000), and at 128x192 twice the steps gained about
# 0.04 m/s. One change against evidence_tum_probe_furnished_frames256 (seeds 0-2): 6,000 steps (cosine over
# 6,000), the same rooms, frames and stage-0 encoder. About 100 min a cell on the 2-core CPU, two side by side:
# it runs across sittings (each cell resumes from its last.ckpt).
name: evidence_tum_probe_furnished_frames256_long
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[256, 384]", --data.init_args.render_step, "3", --data.init_args.frame_step, "1",
       --trainer.max_steps, "6000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
