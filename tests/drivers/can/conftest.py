import itertools

import pytest

_n = itertools.count()


@pytest.fixture
def channel(request):
    """A python-can virtual channel of this test's own (virtual buses with the same channel name share frames)."""
    return f"{request.node.name}-{next(_n)}"
