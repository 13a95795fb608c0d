"""The one exception that reconkin raises for bad input."""

from __future__ import annotations

__all__ = ["MachineError"]


class MachineError(ValueError):
    """Bad input: a machine file, a machine definition, a joint vector, an option.

    The message is one line that names what is wrong and where (file, line, key,
    joint), so the command-line tool can print it as it is and exit with status 2.

    Examples
    --------
    >>> raise MachineError("pa10.toml: joint 2: 'type' must be 'R' or 'T', got 'X'")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: pa10.toml: joint 2: 'type' must be 'R' or 'T', got 'X'
    """
