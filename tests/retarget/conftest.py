import pytest

import retarget.ik.limb as limb_module


@pytest.fixture(scope="module", params=["numba", "numpy"])
def both_backends(request):
    """Runs a module's tests on both IK backends: the compiled kernel and the numpy reference path.
    Use with ``pytestmark = pytest.mark.usefixtures("both_backends")``."""
    old = limb_module.DEFAULT_BACKEND
    limb_module.DEFAULT_BACKEND = request.param
    yield request.param
    limb_module.DEFAULT_BACKEND = old
