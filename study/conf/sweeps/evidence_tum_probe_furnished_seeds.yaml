# The spread of one probe over seeds (study/notebook.md, "TUM layout"): the control cell of
# evidence_tum_probe_furnished_phases (160 furnished rooms at 128x192, 3,000 steps of stage 1) at other seeds, so
# that a probe's change can be set against the spread of the same recipe.
name: evidence_tum_probe_furnished_seeds
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [1, 2]
labels:
  seed_everything: seed
test: true
