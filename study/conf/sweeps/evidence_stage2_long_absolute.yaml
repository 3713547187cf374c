# `evidence_stage2_long` (1,200 steps of stage 2) for Refining in the paper's form: one change against the
# `full` cells of `evidence_ablation_absolute` (absolute output, implied term off), seed 0; its `tracking`
# counterpart is `evidence_stage2_long`'s (the output form and the implied term do not touch tracking mode).
name: evidence_stage2_long_absolute
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0, --trainer.max_steps, "1200",
       --model.init_args.network.init_args.refining_output, absolute,
       --model.init_args.loss_weights, "{local: 1.0, global: 1.0, implied: 0.0}"]
grid:
  seed_everything: [0]
labels:
  seed_everything: seed
test: true
