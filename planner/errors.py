"""The one exception type for bad input: the CLI shows its message as a one-line error and exits 2."""


class InputError(ValueError):
    """Input the user can fix (a scenario, a parameter, a file); the message names the problem."""
