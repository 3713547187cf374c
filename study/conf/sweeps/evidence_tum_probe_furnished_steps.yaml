# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 (study/notebook.md, "TUM layout"):
# with the parallax in view the network reads more of the sideways translation at each step of the probes; does
# it gain with training time too (without the furniture it did not)? One change against
# evidence_tum_probe_furnished_size: 3,000 steps (the cosine schedule over 3,000).
name: evidence_tum_probe_furnished_steps
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]"]
grid:
  trainer.max_steps: [3000]
labels:
  trainer.max_steps: n
test: true
