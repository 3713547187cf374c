# The paper's sequence-length study (Tables 6-7): the full model trained and tested with 5, 7, 9, 11 frames.
name: seq_len
configs: [conf/demo.yaml]
grid:
  data.init_args.seq_len: [5, 7, 9, 11]
labels:
  data.init_args.seq_len: T
args: []
test: true
