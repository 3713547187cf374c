"""Shared fixtures."""

from pathlib import Path

import pytest


@pytest.fixture
def shared_data() -> Path:
    """The real dataset samples in ../shared/data (relative to the project root); skips when absent."""
    root = Path(__file__).parents[1] / ".." / "shared" / "data"
    if not root.is_dir():
        pytest.skip(f"real sample data not found at {root}")
    return root
