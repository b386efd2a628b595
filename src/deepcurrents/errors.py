"""The project's own errors: raised for bad input, printed by the entry points without a traceback."""


class DeepCurrentsError(Exception):
    """Base class of errors that describe a user-fixable problem (bad file, bad config, ...)."""


class ConfigError(DeepCurrentsError, ValueError):
    """A configuration value that cannot work; the message names the key and the problem."""
