# The trainer of the paper's recipes, named by conf/tum_paper.yaml and conf/mixed.yaml: any accelerator, one
# device (several: --trainer.strategy ddp --trainer.devices N --trainer.num_nodes M), 150,000 iterations,
# validation every 5,000. conf/kitti_paper.yaml (float32 pinned) and conf/chairs_pretrain.yaml (300,000
# iterations) name it as their `base` with their one change.
accelerator: auto
devices: 1
max_steps: 150000
val_check_interval: 5000
check_val_every_n_epoch: null
log_every_n_steps: 50
num_sanity_val_steps: 0
