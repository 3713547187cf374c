"""Datasets (KITTI odometry, TUM RGB-D, FlyingChairs, synthetic), windows, frame cache, augmentation and
the LightningDataModules that serve batches in the layout of docs/architecture.md."""
