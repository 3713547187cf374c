# FlowNetS at width 1 on FlyingChairs (conf/chairs_pretrain.yaml): multi-scale EPE with FlowNet's scale
# weights, Adam, lr 1e-4 halved every 100,000 iterations.
class_path: dvo.lit.flow_module.FlowModule
init_args:
  network:
    class_path: dvo.model.flownet.FlowNetS
    init_args: {width: 1.0, batch_norm: false}
  lr: 1.0e-4
  betas: [0.9, 0.999]
  weight_decay: 4.0e-4
  decay_every: 100000
  decay: 0.5
