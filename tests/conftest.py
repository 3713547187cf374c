"""Shared fixtures."""

from pathlib import Path

import pytest


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The real dataset samples in ../shared/data (relative to the project root); skips when absent."""
    root = (Path(__file__).parents[1] / ".." / "shared" / "data").resolve()
    if not root.is_dir():
        pytest.skip(f"real sample data not found at {root} (expected ../shared/data beside the project)")
    return root
