# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 for 3,000 steps (study/notebook.md,
# "TUM layout"): every probe so far started from the stage-0 encoder that learned optical flow in street scenes at
# 64x192. One change against the control cell of evidence_tum_probe_furnished_phases: the encoder of
# evidence_tum_flow (flow in furnished rooms at 128x192, 10 Hz pairs).
name: evidence_tum_probe_furnished_flow
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_tum_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: true
