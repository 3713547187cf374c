# The ablation with Refining in the paper's form. With `refining_output: residual` (the demo's) Refining learns
# a correction so small that removing it, or zeroing the memory, moves the trajectory by under 0.01 t_rel on
# the test and the training sequences alike: the memory cannot show. Here Refining predicts P_{0,t} itself
# (`absolute`, the paper's form) with the implied term off in every mode (docs/model.md, "Refining's output":
# with it the absolute form stays at the mean trajectory), the four modes x 3 seeds from the same stage-1 run,
# `full` first; `study/scripts/interventions.py` then zeroes the memory and forces alpha uniform at test time.
name: evidence_ablation_absolute
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0,
       --model.init_args.network.init_args.refining_output, absolute,
       --model.init_args.loss_weights, "{local: 1.0, global: 1.0, implied: 0.0}"]
grid:
  model.init_args.network.init_args.mode: [full, tracking, no_temporal, no_spatial]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
