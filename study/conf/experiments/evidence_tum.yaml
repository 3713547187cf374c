# After: conf/stages/demo_pairs.yaml, or conf/demo.yaml then study/conf/experiments/evidence.yaml
# The TUM-layout half of the evidence (study/notebook.md), after a stage preset (and, for stage 2, after
# study/conf/experiments/evidence.yaml): hand-held 6-DoF motion at 30 Hz in rooms, read at every 3rd frame
# (`frame_step: 3`, 10 Hz): at 30 Hz and 64x192 a frame pair often moves less than a pixel, at 10 Hz the
# median step is 6 cm and 1.5 deg. 40 training and 4 validation sequences of 300 frames (100 at 10 Hz),
# tested on 6 unseen sequences of 600 frames from another seed. Memory thresholds scaled to that motion
# (about every second state stored, as the KITTI layout's), monitor the translational RPE.
model:
  init_args:
    memory_thresholds: {tum: [0.05, 0.12]}  # [theta_rot rad, theta_trans m]
data:
  init_args:
    layout: tum
    motion: handheld
    sequences: 44
    frames: 300
    seed: 10
    val_count: 4
    frame_step: 3
    test_count: 6
    test_frames: 600
    test_seed: 11
monitor: val/rpe_trans
