"""The one exception type for bad input: the CLI turns it into `error: ...` and exit 2."""

__all__ = ["InputError"]


class InputError(ValueError):
    """Bad input or parameters, worded for the user."""
