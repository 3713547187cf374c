# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 for 3,000 steps (study/notebook.md,
# "TUM layout"): the parallax that tells a sideways step from a turn is a few pixels at 10 Hz. One change against
# the cell `phases-True` of evidence_tum_probe_furnished_phases: 5 Hz (`frame_step: 6`, twice the motion per
# frame pair), with all six phases of each sequence in training (`train_phases`, the same number of pairs as at
# 10 Hz); tested at 5 Hz on the same test paths (RPE is per second, so comparable).
name: evidence_tum_probe_furnished_rate
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000", --data.init_args.sequences, "164",
       --data.init_args.train_phases, "true"]
grid:
  data.init_args.frame_step: [6]
labels:
  data.init_args.frame_step: step
test: true
