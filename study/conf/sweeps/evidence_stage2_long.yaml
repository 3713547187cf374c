# Does Refining act after a longer stage 2? At 400 steps (every other sweep here) validation t_rel is still
# falling in every mode (the ablation's full seed 0: 24.6 % at step 200, 6.4 % at 400; absolute Refining 33.7 %,
# 13.7 %). One change against the ablation's `tracking` and `full` cells: 1,200 steps of stage 2 (the cosine
# schedule spans them), seed 0; `evidence_stage2_long_absolute` is the same for absolute Refining.
name: evidence_stage2_long
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0, --trainer.max_steps, "1200"]
grid:
  model.init_args.network.init_args.mode: [full, tracking]
  seed_everything: [0]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
