"""The marionette command line: the one place that knows rig, drivers, retarget and viewer."""
__version__ = "0.1.0"
