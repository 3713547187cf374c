# Stage 2 of the TUM-layout evidence from evidence_tum_pairs' weights, tested on 6 unseen hand-held
# sequences of 600 frames (200 at 10 Hz). Grown seed by seed (finished cells are kept when the grid grows).
name: evidence_tum_ablation
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml, study/conf/experiments/evidence_tum.yaml]
args: [--model.init_args.init_from, runs/evidence_tum_pairs-seed0]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
