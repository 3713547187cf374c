# Is the learning rate why most benchmark runs do not learn the speed? Their training loss rises again
# after step 1,000 at the preset's constant 1e-3. The same tracking cells as bench_ablation (seeds 1, 2:
# the two that did not learn) with the rate halved every 500 steps (1e-3, 5e-4, 2.5e-4).
name: bench_lr_decay
configs: [conf/bench_synthetic.yaml]
args: [--model.init_args.network.init_args.mode, tracking, --model.init_args.decay_every, "500"]
grid:
  seed_everything: [1, 2]
labels:
  seed_everything: seed
test: true
