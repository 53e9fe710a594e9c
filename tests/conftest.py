"""Fixtures every room's tests share: one H-Anim skeleton and one default skin per session (building the skin is
the slow part)."""
import pytest

from rig import humanoid
from rig.skin_default import default_skin


@pytest.fixture(scope="session")
def skeleton():
    return humanoid(1)


@pytest.fixture(scope="session")
def skin(skeleton):
    return default_skin(skeleton)
