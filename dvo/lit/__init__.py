"""LightningModules, callbacks and the LightningCLI application of `dvo`."""
