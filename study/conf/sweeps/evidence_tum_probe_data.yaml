# A controlled probe of the TUM layout's stage 1 (study/notebook.md, "TUM layout"): at 10 Hz the 40 training
# sequences give 3,960 frame pairs, which the 1,500 steps of 32 pairs see 12 times each; the network reads the
# turns but not the speed. One change against evidence_tum_pairs: four times the training sequences (160, other
# rooms and paths from the same seed), the same 1,500 steps. Tested on the 6 unseen sequences of the ablation.
name: evidence_tum_probe_data
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt]
grid:
  data.init_args.sequences: [164]
labels:
  data.init_args.sequences: seqs
test: true
