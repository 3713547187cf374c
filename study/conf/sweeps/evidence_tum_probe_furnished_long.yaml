# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 with 160 training sequences
# (study/notebook.md, "TUM layout"): four times the rooms read more of the translation on unseen test paths and
# fit less of it on the training ones (tx 0.75 against 0.88), and the validation RPE still fell in the last
# third of the schedule. One change against evidence_tum_probe_furnished_data: 6,000 steps (cosine over 6,000).
name: evidence_tum_probe_furnished_long
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --data.init_args.sequences, "164"]
grid:
  trainer.max_steps: [6000]
labels:
  trainer.max_steps: n
test: true
