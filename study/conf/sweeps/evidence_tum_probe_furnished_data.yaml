# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 for 3,000 steps (study/notebook.md,
# "TUM layout"): that network fits its training translation (tx 0.88) and reads less of it on the unseen test
# rooms (tx 0.50): a generalisation gap. One change against evidence_tum_probe_furnished_steps: four times the
# training sequences (160 rooms and paths instead of 40, the first 44 the same, from the same seed).
name: evidence_tum_probe_furnished_data
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000"]
grid:
  data.init_args.sequences: [164]
labels:
  data.init_args.sequences: seqs
test: true
