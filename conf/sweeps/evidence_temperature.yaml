# The temporal attention's temperature: alpha = softmax(cos / tau). The paper's form is tau = 1 (the
# ablation's `full` cells); here a fixed tau = 0.1 and a tau learned from 0.1, 3 seeds each.
name: evidence_temperature
configs: [conf/demo.yaml, conf/overlays/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0,
       --model.init_args.network.init_args.attention_temperature, "0.1"]
grid:
  model.init_args.network.init_args.learn_temperature: [false, true]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.learn_temperature: learned
  seed_everything: seed
test: true
