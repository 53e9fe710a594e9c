"""The viewer's fixture: one EGL context per test session."""
import pytest


@pytest.fixture(scope="session")
def ctx():
    from viewer.context import create_context
    c = create_context()
    yield c
    c.release()
