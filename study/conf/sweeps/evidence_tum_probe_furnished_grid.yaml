# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192, 3,000 steps (study/notebook.md,
# "TUM layout"): the SE(3) head pools globally, so its linear layer sees what the features are and not where in
# the view, while telling a sideways step from a turn takes comparing the view's parts (parallax). One change
# against evidence_tum_probe_furnished_phases' control and evidence_tum_probe_furnished_seeds (seeds 0, 1, 2):
# `head_grid: [2, 3]` (the 2x3 map of conv6 at 128x192, flattened), the same data, steps and seeds.
name: evidence_tum_probe_furnished_grid
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --model.init_args.network.init_args.head_grid, "[2, 3]",
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
