# The paper's ablation (Table 4) on networks that read motion: the four modes trained for the same 400
# steps (stage 2 of the demo recipe) from the same stage-1 Tracking weights, 3 seeds each (initialisation of
# what stage 1 lacks, window order, augmentation), tested on the separate 6 x 500-frame set.
name: evidence_ablation
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml]
args: [--model.init_args.init_from, runs/evidence_pairs-seed0]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
