"""The LightningDataModules, one a module on the shared base `base.VODataModule` (`dvo.data.datamodules` re-exports
them under the class paths configurations and checkpoints name)."""
