# Why the full model beats Tracking alone: with `refining_output: residual` and a correction D_t near the
# identity, full mode's implied term is Tracking's per-frame loss once more (local + implied), so its Tracking
# trains on twice the per-frame weight. Here `tracking` mode with `loss_weights.local: 2` (one change against
# the ablation's `tracking` cells), 3 seeds from the same stage-1 run.
name: evidence_tracking_local
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0,
       --model.init_args.network.init_args.mode, tracking,
       --model.init_args.loss_weights, "{local: 2.0, global: 1.0, implied: 1.0}"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
