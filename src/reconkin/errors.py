"""The exceptions of reconkin: bad input, and a failed internal cross-check."""

from __future__ import annotations

from .display import one_line

__all__ = ["MachineError", "InternalError"]


class MachineError(ValueError):
    """Bad input: a machine file, a machine definition, a joint vector, an option.

    The message is one line that names what is wrong and where (file, line, key,
    joint, parameter), so the command-line tool can print it as it is and exit with
    status 2: whatever it quotes (a name or a path from a file, the repr of an array)
    is made one printable line by :func:`reconkin.display.one_line`.

    Examples
    --------
    >>> raise MachineError("pa10.toml: joint 2: 'type' must be 'R' or 'T', got 'X'")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: pa10.toml: joint 2: 'type' must be 'R' or 'T', got 'X'
    >>> print(MachineError("two\\nlines.toml: no such file"))
    two\\nlines.toml: no such file
    """

    def __init__(self, *args: object) -> None:
        super().__init__(*map(one_line, args))


class InternalError(RuntimeError):
    """A result of the library failed its own cross-check: a bug, not bad input.

    Raised, for example, when a generated kernel disagrees with the reference
    implementation (:func:`reconkin.kernels.verify_kernel`). Input was accepted;
    please report the machine and the message.

    Examples
    --------
    >>> issubclass(InternalError, RuntimeError), issubclass(InternalError, ValueError)
    (True, False)
    """

    def __init__(self, *args: object) -> None:
        super().__init__(*map(one_line, args))
