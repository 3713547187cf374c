# Stage 2 of the TUM-layout evidence in furnished rooms at 128x192 from the weights of the stage-1 recipe the
# probes measured most (study/notebook.md, "TUM layout": 160 furnished rooms, 3,000 steps; the control cell of
# study/conf/sweeps/evidence_tum_probe_furnished_phases.yaml), the same data options, tested on the 6 unseen hand-held
# test paths (600 frames, 200 at 10 Hz) in rooms furnished alike; as evidence_tum_ablation.
name: evidence_tum_furnished_ablation
configs: [conf/demo.yaml, study/conf/experiments/evidence.yaml, study/conf/experiments/evidence_tum.yaml,
          study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.init_from, runs/evidence_tum_probe_furnished_phases-phasesFalse,
       --data.init_args.image_size, "[128, 192]", --data.init_args.sequences, "164"]
grid:
  model.init_args.network.init_args.mode: [tracking, no_temporal, no_spatial, full]
  seed_everything: [0, 1, 2]
labels:
  model.init_args.network.init_args.mode: ""
  seed_everything: seed
test: true
