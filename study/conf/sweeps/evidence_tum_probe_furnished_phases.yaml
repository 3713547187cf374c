# A controlled probe of the TUM layout's stage 1 in furnished rooms at 128x192 for 3,000 steps (study/notebook.md,
# "TUM layout"): more rooms was the lever of the probes, but each rendered room is read at 10 Hz from 30 Hz
# footage, so two thirds of its frames were never seen. One change against evidence_tum_probe_furnished_data
# (the cell `phases-False`, run again beside it on the same machine, one thread each): the training windows
# come from all three phases of each sequence (`train_phases`: 3x the frame pairs of the same 160 rooms).
name: evidence_tum_probe_furnished_phases
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[128, 192]", --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  data.init_args.train_phases: [false, true]
labels:
  data.init_args.train_phases: phases
test: true
