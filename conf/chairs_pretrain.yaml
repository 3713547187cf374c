# FlowNetS pretraining of the encoder on FlyingChairs (multi-scale EPE, FlowNet's scale weights), 300,000
# iterations. A VO run then loads the encoder with
#   --model.init_args.network.init_args.encoder_weights runs/<this run>/checkpoints/last.ckpt
seed_everything: 0
trainer:
  base: trainer/paper.yaml
  max_steps: 300000
model: model/chairs_pretrain.yaml
data: data/chairs.yaml
monitor: val/epe
save_every_n_steps: 1000
