# The TUM-layout network (weights/tum-synthetic.ckpt), stage 2: the demo's full network at width 1/8 with the
# memory thresholds of hand-held motion at 30 Hz (conf/model/tum_synthetic.yaml: 0.03 rad or 0.05 m since the
# last stored view) on 11-frame windows of rendered hand-held footage (conf/data/synthetic_tum.yaml), from the
# weights of stage 1 (conf/stages/tum_synthetic_pairs.yaml, itself from stage 0, tum_synthetic_flow.yaml):
#   dvo demo --runs-dir runs/tum --config conf/tum_synthetic.yaml \
#     --pairs-config conf/stages/tum_synthetic_pairs.yaml --flow-config conf/stages/tum_synthetic_flow.yaml
seed_everything: 0
trainer: trainer/cpu_demo.yaml
model: model/tum_synthetic.yaml
data: data/synthetic_tum.yaml
monitor: val/rpe_trans
save_every_n_steps: 200
