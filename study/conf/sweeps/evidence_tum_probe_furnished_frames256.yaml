# A controlled probe of the TUM layout's stage 1 in furnished rooms (study/notebook.md, "TUM layout"): at 128x192
# the classic baseline reads the sideways and vertical direction of a step hardly at all (unit-vector
# correlation 0.27 / 0.20 on the test paths) and at 256x384 well (0.72 / 0.71): the texture that tells a step
# from a turn is finer than a pixel at 128x192. One change against evidence_tum_probe_furnished_phases' control
# and evidence_tum_probe_furnished_seeds (160 rooms, 3,000 steps, seeds 0-2): frames of 256x384, the same rooms,
# paths and 10 Hz frames (rendered with `render_step: 3` and read with `frame_step: 1`: the frames that
# `frame_step: 3` reads from the full footage, at a third of the rendering time), the same stage-0 encoder.
name: evidence_tum_probe_furnished_frames256
configs: [conf/stages/demo_pairs.yaml, study/conf/experiments/evidence_tum.yaml, study/conf/experiments/evidence_tum_furnished.yaml]
args: [--model.init_args.network.init_args.encoder_weights, runs/evidence_flow-seed0/checkpoints/last.ckpt,
       --data.init_args.image_size, "[256, 384]", --data.init_args.render_step, "3", --data.init_args.frame_step, "1",
       --trainer.max_steps, "3000", --data.init_args.sequences, "164"]
grid:
  seed_everything: [0, 1, 2]
labels:
  seed_everything: seed
test: true
