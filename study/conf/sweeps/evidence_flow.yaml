# Stage 0 of the evidence benchmark (study/scripts/bench_synthetic.sh): FlowNetS on rendered optical flow,
# the demo's preset. One cell; the sweep makes it resumable and skipped once finished.
name: evidence_flow
configs: [conf/stages/demo_flow.yaml]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: false
