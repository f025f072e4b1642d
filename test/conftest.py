"""Test-wide settings: DDS stays on loopback, in a domain of this run's own; every test starts
from the same global random state."""

import os

import numpy as np
import pytest
import torch

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
# A domain per test run so parallel runs on one machine never see each other's nodes.
os.environ.setdefault("ROS_DOMAIN_ID", str(10 + os.getpid() % 90))
os.environ.setdefault("MUJOCO_GL", "osmesa")


@pytest.fixture(autouse=True)
def _seeded_global_rngs():
    """The same global torch / numpy random state at the start of every test, so that a test's
    random draws do not depend on which tests ran before it (a branch-order test once failed
    only when run after test_guidance)."""
    torch.manual_seed(0)
    np.random.seed(0)
