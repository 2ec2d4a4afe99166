"""Shared fixtures: numpy floating-point errors raise instead of warning or passing silently."""

import numpy as np
import pytest

from safesep.design import design_separation
from safesep.mission import default_mission


@pytest.fixture(autouse=True)
def numpy_errors_raise():
    """Every test runs with np.seterr(all="raise"); the previous settings are restored after."""
    old = np.seterr(all="raise")
    try:
        yield
    finally:
        np.seterr(**old)


@pytest.fixture
def mission():
    """The built-in BIROS/AVANTI mission of the paper."""
    return default_mission()


@pytest.fixture
def design(mission):
    """The paper's baseline design (Eqs. 16-17, k = 3)."""
    return design_separation(mission)


@pytest.fixture
def rng():
    """A fixed-seed generator, fresh in each test."""
    return np.random.default_rng(20150501)
