# Stage 0 of the demo recipe (conf/stages/demo_flow.yaml): FlowNetS at width 1/8 with batch norm (the encoder
# of the later stages), multi-scale EPE.
class_path: dvo.lit.flow_module.FlowModule
init_args:
  network:
    class_path: dvo.model.flownet.FlowNetS
    init_args: {width: 0.125, batch_norm: true}
  lr: 1.0e-3
  betas: [0.9, 0.999]
  weight_decay: 4.0e-4
  decay_every: 100000
  decay: 0.5
