import os
from pathlib import Path

import numpy as np
import pytest

# ../shared beside the checkout holds the flight data and the reference sheet (read-only).
SHARED = Path(os.environ.get("ALEXCORE_SHARED", Path(__file__).resolve().parents[2] / "shared"))


@pytest.fixture
def shared():
    assert SHARED.is_dir(), f"shared data not found at {SHARED} (set ALEXCORE_SHARED)"
    return SHARED


@pytest.fixture
def rng():
    return np.random.default_rng(12345)
