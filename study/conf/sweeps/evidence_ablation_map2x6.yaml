# The ablation with precise BatchNorm statistics (evidence_ablation_precise.yaml) on frames of 128x384, where
# conv6 is a 2x6 map (12 positions for the spatial attention instead of 1x3's 3): stage 2 from
# evidence_pairs_map2x6's stage 1, tested on the same 6 unseen sequences rendered at that size. Modes in the
# order that answers first (tracking against full, then the two ablations); about 4x the compute of a 64x192 cell.
name: evidence_ablation_map2x6
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml, study/conf/experiments/evidence_map2x6.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs_map2x6-seed0, --precise_bn_batches, "100"]
grid:
  model.init_args.network.init_args.mode: [tracking, full, no_spatial, no_temporal]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
