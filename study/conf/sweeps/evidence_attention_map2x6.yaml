# The temporal attention's temperature and similarity on the 2x6 map (study/notebook.md, "A 2x6 spatial map"),
# where the seeds spread by 0.3-0.8 points: the full model with tau learned from 0.1, with the paper's cosine
# similarity (evidence_temperature.yaml's change) and with the similarity centred on the memory's mean
# (evidence_similarity.yaml's), 3 seeds each, against evidence_ablation_map2x6's `full` cells (the paper's
# tau = 1). Same stage 1, precise BatchNorm statistics and test sequences as that ablation.
name: evidence_attention_map2x6
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml, study/conf/experiments/evidence_map2x6.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs_map2x6-seed0, --precise_bn_batches, "100",
       --model.init_args.network.init_args.mode, full,
       --model.init_args.network.init_args.attention_temperature, "0.1",
       --model.init_args.network.init_args.learn_temperature, "true"]
grid:
  model.init_args.network.init_args.attention_similarity: [cosine, centred]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.attention_similarity: ""
  seed_everything: seed
test: true
