# The temporal attention's temperature: alpha = softmax(cos / tau). The paper's form is tau = 1 (the
# ablation's `full` cells); here tau learned from 0.1 (sharper by 10x at the start), 3 seeds.
name: evidence_temperature
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0,
       --model.init_args.network.init_args.attention_temperature, "0.1",
       --model.init_args.network.init_args.learn_temperature, "true"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
