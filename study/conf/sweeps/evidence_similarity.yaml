# The temporal attention's similarity: S = cos(G - mean, m_i - mean), the mean over the filled slots
# (`attention_similarity: centred`), against the paper's cos(G, m_i). One change against
# `evidence_temperature` (tau learned from 0.1 in both), 3 seeds from the same stage-1 run.
name: evidence_similarity
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0,
       --model.init_args.network.init_args.attention_temperature, "0.1",
       --model.init_args.network.init_args.learn_temperature, "true",
       --model.init_args.network.init_args.attention_similarity, centred]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
