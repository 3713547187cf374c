# Sequence-length overlay: train (and, by default, evaluate) with 11-frame windows (the paper's Tables 6-7).
data:
  init_args:
    seq_len: 11
