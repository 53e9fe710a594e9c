"""The drivers' one exception base."""


class BusError(Exception):
    """Something on the wire went wrong; the message says what to check."""
