# The ablation in the paper's form (evidence_ablation_absolute.yaml) with precise BatchNorm statistics
# (`--precise_bn_batches 100`, as evidence_ablation_precise.yaml). Tracking is not touched by the absolute form:
# its cells are evidence_ablation_precise's, so this sweep trains the three memory modes.
name: evidence_ablation_absolute_precise
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0,
       --model.init_args.network.init_args.refining_output, absolute,
       --model.init_args.loss_weights, "{local: 1.0, global: 1.0, implied: 0.0}",
       --precise_bn_batches, "100"]
grid:
  model.init_args.network.init_args.mode: [full, no_temporal, no_spatial]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
