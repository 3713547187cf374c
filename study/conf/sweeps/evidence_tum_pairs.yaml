# Stage 1 of the TUM-layout evidence: Tracking on random pairs of the hand-held sequences at 10 Hz, from the
# KITTI-layout stage 0 encoder (FlowNetS on rendered flow; flow is flow).
name: evidence_tum_pairs
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: false
