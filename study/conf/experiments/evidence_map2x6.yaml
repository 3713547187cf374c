# After: conf/stages/demo_pairs.yaml, or conf/demo.yaml then study/conf/experiments/evidence.yaml
# The evidence benchmark with a spatial map larger than 1x3 (study/notebook.md, "A 2x6 spatial map"): the same
# streets, motion and test sequences rendered at 128x384, so that conv6 is 2x6 and the spatial attention of
# Refining weighs 12 positions instead of 3. Everything else is the 64x192 benchmark's; the encoder of stage 0
# (trained at 64x192) is convolutional and reads any size.
data:
  init_args:
    image_size: [128, 384]
