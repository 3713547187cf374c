# After: conf/stages/demo_pairs.yaml then study/conf/experiments/evidence_tum.yaml, or conf/demo.yaml then study/conf/experiments/evidence.yaml then study/conf/experiments/evidence_tum.yaml
# The TUM layout in furnished rooms (study/notebook.md, "TUM layout"), after study/conf/experiments/evidence_tum.yaml:
# 48 furniture boxes a room instead of 14, on the same camera paths (the poses are drawn before the scene).
# With 14, most hand-held views show one or two nearly planar walls, where a sideways translation moves the
# image as a turn does, and the network reads the turns only; the furniture puts depth edges in view.
data:
  init_args:
    room_objects: 48
