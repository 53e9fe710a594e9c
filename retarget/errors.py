"""The retarget package's one exception base."""


class RetargetError(Exception):
    """A motion could not be solved, generated or retargeted; the message says why."""
