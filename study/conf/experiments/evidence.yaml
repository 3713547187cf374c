# After: conf/demo.yaml
# The evidence benchmark (study/notebook.md, study/scripts/bench_synthetic.sh), after `conf/demo.yaml`: the demo's
# recipe and training data (40 training and 4 validation sequences of 200 frames, seed 0), tested on a separate
# set of 6 sequences of 500 frames rendered from seed 1 (other streets, other motion, 3,000 test frames), so
# that the spread over seeds can be smaller than the effects. The sweeps pass `init_from` (stage 1) and the grid.
trainer:
  enable_progress_bar: false
data:
  init_args:
    test_count: 6
    test_frames: 500
    test_seed: 1
