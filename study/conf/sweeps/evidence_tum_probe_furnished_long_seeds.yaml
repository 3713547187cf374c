# The 6,000-step probe (evidence_tum_probe_furnished_long, seed 0: one run) at other seeds (study/notebook.md,
# "TUM layout"), so that its gain over the 3,000-step recipe can be set against the spread over seeds.
name: evidence_tum_probe_furnished_long_seeds
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --data.init_args.sequences, "164", --trainer.max_steps, "6000"]
grid:
  seed_everything: [1, 2]
labels:
  seed_everything: seed
test: true
