# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 for 6,000 steps (study/notebook.md,
# "TUM layout"): 4x the rooms was the largest step of the probes, twice the steps gained less. One change against
# evidence_tum_probe_furnished_long: twice the training sequences again (320 rooms and paths, the first 164 the
# same, from the same seed).
name: evidence_tum_probe_furnished_rooms
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "6000"]
grid:
  data.init_args.sequences: [324]
labels:
  data.init_args.sequences: seqs
test: true
