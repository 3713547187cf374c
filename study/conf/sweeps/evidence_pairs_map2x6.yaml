# Stage 1 of the evidence benchmark at 128x384 (conv6 2x6): Tracking on random pairs from stage 0's encoder, as
# evidence_pairs.yaml with the frames twice as tall and wide. The start of evidence_ablation_map2x6's cells.
name: evidence_pairs_map2x6
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_map2x6.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: false
