# The demo's trainer (conf/demo.yaml, stage 2 of the demo recipe): CPU, deterministic, 400 steps, validation
# every 200. Stages 0 and 1 (conf/stages/) name it as their `base` with their own step counts.
accelerator: cpu
devices: 1
max_steps: 400
val_check_interval: 200
check_val_every_n_epoch: null
log_every_n_steps: 10
num_sanity_val_steps: 0
deterministic: true
