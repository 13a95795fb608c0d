"""The ``reconkin`` command: a thin layer that parses, calls the library, prints.

Each sub-command lives in its own module of :mod:`reconkin.cli.commands`, which
defines ``NAME``, ``HELP``, ``add_arguments(parser)`` and ``run(args) -> int``; this
module finds them, builds the parser and turns every :class:`MachineError` into one
line on stderr (``reconkin: error: ...``) and exit status 2, never a traceback. What
the sub-commands share (parsing joint values, printing JSON) is in
:mod:`reconkin.cli.support`, so that they need nothing of this module.

Exit statuses of :func:`main`:

* 0: done;
* 2: bad input (one line on stderr, naming what and where), or the output cannot be
  written (``reconkin: error: cannot write output: No space left on device``);
* 3: an internal cross-check failed (a bug in reconkin, not in the input): one line
  saying so;
* 130: interrupted (Ctrl-C, or SIGTERM or SIGHUP, which are handled as Ctrl-C: what
  was done is saved, a running compiler is stopped), one line on stderr;
* 141: the reader of the output went away (``reconkin machines | head -1``): the rest
  of the output is dropped quietly, the status a program killed by SIGPIPE has.

A command may return another status of its own (``catalogue build``: 1 when some
structures failed). Text on stdout and stderr that the terminal's encoding cannot
show is written with backslash escapes; control, format and line-separator characters
of names, paths, messages and warnings are escaped (:func:`reconkin.support.display.one_line`),
so that an error is always one line and no terminal escape from a file or an argument
reaches the terminal.
"""

from __future__ import annotations

import argparse
import errno
import importlib
import os
import pkgutil
import signal
import sys
import threading
import warnings
from typing import Sequence

from .support import (add_machine_argument, format_matrix, json_safe, parse_numbers,
                      parse_q, parse_values, print_json, q_units)
from ..support.display import one_line
from ..errors import BuildError, InternalError, MachineError
from ..machine import Machine

__all__ = ["main", "parse_q", "parse_values", "parse_numbers", "q_units", "print_json", "json_safe",
           "format_matrix", "add_machine_argument", "EXIT_BAD_INPUT",
           "EXIT_INTERRUPTED", "EXIT_BROKEN_PIPE", "EXIT_INTERNAL", "EXIT_ENVIRONMENT"]

EXIT_BAD_INPUT = 2
EXIT_INTERRUPTED = 130
EXIT_BROKEN_PIPE = 141
EXIT_INTERNAL = 3
#: The environment failed: no C compiler for ``--backend c``, a failed build.
EXIT_ENVIRONMENT = 4


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line and exit status 2."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse API
        command = self.prog.partition(" ")[2]    # "reconkin catalogue query" -> the part
        raise MachineError(f"{command}: {message}" if command else message)   # after it


def _command_modules() -> list:
    from . import commands
    names = sorted(m.name for m in pkgutil.iter_modules(commands.__path__)
                   if not m.name.startswith("_"))
    return [importlib.import_module(f"{commands.__name__}.{name}") for name in names]


def _add_geometry_option(parser: argparse.ArgumentParser) -> None:
    """``--geometry G.toml`` for a sub-command that takes MACHINE (and has no
    ``--geometry`` of its own): the geometry of a structure code given as MACHINE."""
    if (any(a.dest == "machine" for a in parser._actions)
            and "--geometry" not in parser._option_string_actions):
        parser.add_argument("--geometry", dest="structure_geometry", metavar="G.toml",
                            help="with a structure code as MACHINE (e.g. "
                                 "R-90.R0.R90.R-90.R90.R0): its CNC-R GKM geometry file, "
                                 "or a shipped geometry's name (pa10-modules)")


def _resolve_structure(args: argparse.Namespace) -> None:
    """MACHINE given as a structure code becomes the machine it names
    (:class:`reconkin.io.StructureName`): under ``--geometry G.toml``, or with symbolic
    lengths for ``--geometry symbolic``; a code without either is refused by
    :func:`reconkin.io.load` in one line."""
    from .. import io
    text = getattr(args, "machine", None)
    geometry = getattr(args, "structure_geometry", None)
    if not io.is_structure_code(text):
        if geometry is not None:
            raise MachineError(f"--geometry {geometry}: goes with a structure code as "
                               f"MACHINE (e.g. R-90.R0.R90.R-90.R90.R0), not with "
                               f"{one_line(str(text))}")
        return
    if geometry is not None or getattr(args, "geometry", None) == "symbolic":
        args.machine = io.StructureName(text, _structure_machine(text, geometry))


def _structure_machine(code: str, geometry: "str | None") -> Machine:
    """The machine of the structure ``code`` under the GKM geometry file ``geometry`` (a
    path or a shipped geometry's name: :func:`reconkin.gkm.concrete_machine`); without
    one, the structure with every θ, d, a 0, for symbolic work (whose geometry symbols
    replace them)."""
    from .. import gkm
    if geometry is not None:
        return gkm.concrete_machine(code, geometry)
    zeros = (0,) * gkm.N_JOINTS
    return gkm.specialise(code, gkm.Geometry(zeros, zeros, zeros),
                          name=f"GKM {code} (symbolic geometry)")


def _parser() -> tuple[argparse.ArgumentParser, dict]:
    p = _Parser(prog="reconkin", description="Kinematics of reconfigurable machines "
                "(standard DH): forward kinematics, Jacobians by the vector and "
                "Newton-Euler methods, the CNC-R Global Kinematic Model.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    runners = {}
    for module in _command_modules():
        s = sub.add_parser(module.NAME, help=module.HELP, description=module.HELP)
        module.add_arguments(s)
        _add_geometry_option(s)
        runners[module.NAME] = module.run
    return p, runners


_VALUE_OPTIONS = ("--q", "--fix", "--xrange", "--yrange", "--pose", "--q0")


def _join_negative_values(argv: list[str]) -> list[str]:
    """Let ``--q -90,0`` through: argparse would take ``-90,0`` for an option.

    Applies to the options of :data:`_VALUE_OPTIONS`, whose values are comma lists
    that may start with a minus sign.
    """
    out: list[str] = []
    it = iter(argv)
    for arg in it:
        if arg in _VALUE_OPTIONS:
            nxt = next(it, None)
            out.append(arg if nxt is None else f"{arg}={nxt}")
        else:
            out.append(arg)
    return out


class _OutputError(Exception):
    """A write to stdout failed (``error``: the OSError); raised by _GuardedStdout."""

    def __init__(self, error: OSError) -> None:
        super().__init__(str(error))
        self.error = error


class _GuardedStdout:
    """``sys.stdout`` while a command runs: an OSError of a write or a flush (a closed
    pipe, a full disk) becomes :class:`_OutputError`, told apart from the errors of
    the files a command reads or writes."""

    def __init__(self, stream) -> None:
        self._stream = stream

    def write(self, text: str) -> int:
        try:
            return self._stream.write(text)
        except OSError as exc:
            raise _OutputError(exc) from None

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except OSError as exc:
            raise _OutputError(exc) from None

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


class _ClosedStdout:
    """``sys.stdout`` of a process started without one (``>&-``; Python sets it to
    None and would drop every line in silence): writing is an error, as for a
    closed descriptor."""

    def write(self, text: str) -> int:
        raise OSError(errno.EBADF, "standard output is closed")

    def flush(self) -> None:
        pass

    def isatty(self) -> bool:
        return False

    def fileno(self) -> int:
        raise OSError(errno.EBADF, "standard output is closed")


def _tolerant_encoding() -> None:
    """Characters that stdout's or stderr's encoding cannot write (a name in
    Cyrillic with ``PYTHONIOENCODING=ascii``) become backslash escapes, not errors."""
    for stream in (sys.stdout, sys.stderr):
        try:
            if getattr(stream, "errors", "backslashreplace") == "strict":
                stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):
            pass


def _say(line: str) -> None:
    """One line on stderr, never an error of its own (stderr may be closed or full)."""
    try:
        print(one_line(line), file=sys.stderr, flush=True)
    except (OSError, ValueError, AttributeError):
        pass


def _warning_line(message, category, filename, lineno, file=None, line=None) -> None:
    """A warning as one line on stderr (reconkin's own say what they are about)."""
    text = str(message)
    _say(text if text.startswith("reconkin:") else f"reconkin: {category.__name__}: {text}")


def _silence(stream) -> None:
    """Point the file descriptor under ``stream`` at /dev/null, so that what is still
    buffered is dropped at exit instead of failing again (the recipe of the Python
    documentation for SIGPIPE)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        try:
            os.dup2(devnull, stream.fileno())
        finally:
            os.close(devnull)
    except (OSError, ValueError, AttributeError):
        pass


def _output_failed(error: BaseException, stream) -> int:
    _silence(stream)
    if isinstance(error, BrokenPipeError):
        return EXIT_BROKEN_PIPE
    reason = getattr(error, "strerror", None) or str(error)
    _say(f"reconkin: error: cannot write output: {reason}")
    return EXIT_BAD_INPUT


def _dispatch(argv: Sequence[str] | None, stream) -> int:
    args_list = _join_negative_values(list(sys.argv[1:] if argv is None else argv))
    try:
        parser, runners = _parser()
        args = parser.parse_args(args_list)
        _resolve_structure(args)
        return runners[args.command](args)
    except MachineError as exc:
        _say(f"reconkin: error: {exc}")
        return EXIT_BAD_INPUT
    except BuildError as exc:
        _say(f"reconkin: error: {exc}")
        return EXIT_ENVIRONMENT
    except InternalError as exc:
        _say(f"reconkin: internal error (a bug in reconkin, not in the input; please "
             f"report it with the command): {exc}")
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        _say("reconkin: interrupted")
        return EXIT_INTERRUPTED
    except _OutputError as exc:
        return _output_failed(exc.error, stream)
    except BrokenPipeError as exc:          # written to stdout's binary buffer
        return _output_failed(exc, stream)
    except RecursionError:
        _say("reconkin: error: the input is nested too deeply to be processed")
        return EXIT_BAD_INPUT
    except MemoryError:
        _say("reconkin: error: not enough memory for this input")
        return EXIT_BAD_INPUT


def _interrupt(signum, frame) -> None:
    """SIGTERM and SIGHUP as Ctrl-C: the work stops where it is, saves what it did and
    stops the programs it started (a compiler runs in a session of its own, so the
    terminal's hang-up does not reach it)."""
    raise KeyboardInterrupt


def _stop_signals() -> dict:
    """Handle SIGTERM and SIGHUP as Ctrl-C where they would end the process at once
    (not where they are ignored, as under ``nohup``); the handlers replaced, to put
    back."""
    if threading.current_thread() is not threading.main_thread():
        return {}
    saved = {}
    for name in ("SIGTERM", "SIGHUP"):
        sig = getattr(signal, name, None)
        if sig is not None and signal.getsignal(sig) is signal.SIG_DFL:
            saved[sig] = signal.signal(sig, _interrupt)
    return saved


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status: 0, 2 for bad input or output
    that cannot be written, 130 when interrupted, 141 when stdout was closed early
    (see the module docstring)."""
    _tolerant_encoding()
    original = stream = sys.stdout
    original_err = sys.stderr
    if original_err is None:            # closed at start: diagnostics go nowhere, and
        sys.stderr = open(os.devnull, "w", encoding="utf-8")  # never to stdout
    if stream is None:
        stream = _ClosedStdout()
    if not isinstance(stream, _GuardedStdout):
        sys.stdout = _GuardedStdout(stream)
    handlers = _stop_signals()
    try:
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _warning_line
                status = _dispatch(argv, stream)
        except SystemExit as exc:           # --help, or a command's own exit
            status = exc
        try:
            if sys.stdout is not None:
                sys.stdout.flush()
        except _OutputError as exc:
            failed = _output_failed(exc.error, stream)
            if isinstance(status, SystemExit) and status.code not in (0, None):
                raise status from None      # a command's own status (Ctrl-C: 130) wins
            return failed
        except KeyboardInterrupt:
            _say("reconkin: interrupted")
            return EXIT_INTERRUPTED
        if isinstance(status, SystemExit):
            raise status
        return status
    finally:
        for sig, handler in handlers.items():
            signal.signal(sig, handler)
        if isinstance(sys.stdout, _GuardedStdout):
            sys.stdout = original
        if original_err is None:
            sys.stderr.close()
            sys.stderr = None


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
