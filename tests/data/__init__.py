"""Scripts writing tiny fake datasets in the real on-disk layouts (`python -m tests.data.kitti.data DIR`)."""
