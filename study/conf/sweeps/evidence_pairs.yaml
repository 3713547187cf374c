# Stage 1 of the evidence benchmark: Tracking on random pairs from stage 0's encoder (the demo's preset).
# Every cell of the evidence sweeps starts from this one run's weights (`init_from`).
name: evidence_pairs
configs: [conf/stages/demo_pairs.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: false
