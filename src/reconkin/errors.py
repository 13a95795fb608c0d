"""The exceptions of reconkin: bad input, a failure of the environment (no compiler,
a failed build), and a failed internal cross-check."""

from __future__ import annotations

from .support.display import one_line

__all__ = ["MachineError", "BuildError", "InternalError"]


class MachineError(ValueError):
    """Bad input: a machine file, a machine definition, a joint vector, an option.

    The message is one line that names what is wrong and where (file, line, key,
    joint, parameter), so the command-line tool can print it as it is and exit with
    status 2: whatever it quotes (a name or a path from a file, the repr of an array)
    is made one printable line by :func:`reconkin.support.display.one_line`.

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


class BuildError(RuntimeError):
    """Compiled code could not be built or loaded: the environment's failure, not the
    input's.

    Raised by the compiled backends when no C compiler is found, the compiler fails or
    runs out of time, or the kernel cache can be neither written nor loaded. It is
    not a :class:`MachineError`: code that catches bad input does not take a missing
    compiler for a verdict on its machine (the sweeps that store results record it as
    a failure of the environment). The message is one line; the command-line tool
    prints it and exits with status 4. With the default backends a BuildError is not
    raised: the reference answers instead, after one warning line.

    Examples
    --------
    >>> issubclass(BuildError, MachineError), issubclass(BuildError, RuntimeError)
    (False, True)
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
