"""The project's own errors: raised for bad input, printed by the entry points without a traceback."""


class DeepCurrentsError(Exception):
    """Base class of errors that describe a user-fixable problem (bad file, bad config, ...).

    before_start: raised before a run wrote anything of its own (its data, network and starting point were being
    built), so the entry point may remove the run folder Hydra made for it (`cli.run_reporting_errors`)."""

    before_start: bool = False


class ConfigError(DeepCurrentsError, ValueError):
    """A configuration value that cannot work; the message names the key and the problem."""
