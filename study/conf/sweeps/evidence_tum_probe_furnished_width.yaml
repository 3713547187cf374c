# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 for 3,000 steps (study/notebook.md,
# "TUM layout"): the width-1/8 network fits even its training paths' translation poorly. One change against
# evidence_tum_probe_furnished_phases' control and evidence_tum_probe_furnished_seeds (seeds 0, 1, 2): width 1/4
# (stage 0 too: evidence_flow_wide's encoder), the same data, steps and seeds.
name: evidence_tum_probe_furnished_width
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow_wide-seed0/checkpoints/last.ckpt,
       --model.init_args.network.init_args.width, "0.25",
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
