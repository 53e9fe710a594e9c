"""The viewer's one exception base."""


class ViewerError(Exception):
    """A skin, a render target or a display could not be used; the message says why."""
