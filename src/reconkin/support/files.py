"""Writing output files safely: checked first, written atomically, links kept.

Every file that reconkin writes (generated code, maps, CSV, reports, machine files)
goes through this module, so that all writers behave the same way:

* A symbolic link is followed: its target is replaced and the link is kept.
* A path that exists and is not a regular file (a directory, a FIFO, a device node,
  a socket) is refused with a :class:`~reconkin.errors.MachineError` — never replaced.
* The file is written to a temporary file in the target's folder and renamed over the
  target (``os.replace``), so the target is never half written, and a failure leaves
  the old file (or no file) and no temporary behind.
* The new file gets the mode of the file it replaces, or ``0o666 & ~umask`` for a new
  file (the permissions ``open()`` would have given it; ``mkstemp`` alone gives 0600).
* Any ``OSError`` becomes one :class:`~reconkin.errors.MachineError` line naming the path.
* A path inside the installed reconkin package (its built-in machines, its code) is
  refused, and so is a path that is the same file (``os.path.samefile``: by device and
  inode, so through links and other spellings) as an input of the running command
  (:func:`set_inputs`): an output never destroys an input.

:func:`check_writable` runs the checks alone, so that a command can refuse a bad output
path *before* a long computation; :func:`write_all` writes several files and renames
them only after all were written.

Examples
--------
>>> import os, tempfile
>>> folder = tempfile.mkdtemp()
>>> target = os.path.join(folder, "a.txt")
>>> _ = atomic_write_text(target, "hello\\n")
>>> open(target).read()
'hello\\n'
>>> os.symlink("a.txt", os.path.join(folder, "link.txt"))
>>> _ = atomic_write_text(os.path.join(folder, "link.txt"), "again\\n")
>>> os.path.islink(os.path.join(folder, "link.txt")), open(target).read()
(True, 'again\\n')
>>> check_writable(folder)  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
reconkin.errors.MachineError: ...: is a directory, expected a file name
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path
from typing import Callable, Iterable, Sequence

from ..errors import MachineError

__all__ = ["check_writable", "atomic_write", "atomic_write_text", "atomic_write_bytes",
           "write_all", "new_file_mode", "set_inputs", "inputs", "package_folder",
           "file_kind"]

WriteFn = Callable[[str], None]
"""Writes the whole content to the (temporary) file name it is given."""


def _label(path: str | os.PathLike, option: str | None) -> str:
    return f"{option} {os.fspath(path)}" if option else os.fspath(path)


_INPUTS: tuple[tuple[str, Path], ...] = ()


def set_inputs(*paths: str | os.PathLike | None) -> None:
    """Declare the input files of the running command; no output may be one of them.

    Replaces the previous declaration. ``None`` and paths that are no existing file
    (a built-in machine's name, say) are skipped. A command-line sub-command that
    writes files calls this first with every file it reads.

    Examples
    --------
    >>> import os, tempfile
    >>> path = os.path.join(tempfile.mkdtemp(), "machine.toml")
    >>> _ = open(path, "w").write("name = 'x'\\n")
    >>> set_inputs(path)
    >>> check_writable(path, option="-o")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: -o ...machine.toml: is an input of this command (...machine.toml); refusing to overwrite it
    >>> set_inputs()
    """
    global _INPUTS
    _INPUTS = tuple((os.fspath(p), Path(os.path.realpath(os.fspath(p))))
                    for p in paths if p is not None and os.path.isfile(os.fspath(p)))


def inputs() -> tuple[Path, ...]:
    """The input files declared by :func:`set_inputs` (resolved)."""
    return tuple(path for _, path in _INPUTS)


def package_folder() -> Path:
    """The folder of the installed reconkin package (resolved); never written to."""
    return Path(os.path.realpath(__file__)).parent.parent


def _refuse_inputs(target: Path, label: str) -> None:
    """MachineError if ``target`` lies in the package or is the same file as an input."""
    if target.is_relative_to(package_folder()):
        raise MachineError(f"{label}: lies inside the installed reconkin package "
                           f"({package_folder()}); refusing to write there")
    for given, path in _INPUTS:
        try:
            same = os.path.samefile(target, path)
        except OSError:
            same = target == path
        if same:
            raise MachineError(f"{label}: is an input of this command ({given}); "
                               f"refusing to overwrite it")


def file_kind(mode: int) -> str:
    """What a ``stat`` mode that is not a regular file names, for a one-line message:
    ``"a directory"``, ``"a FIFO"``, ``"a socket"``, ``"a character device"``, ``"a block
    device"``, ``"a link"`` (from ``lstat``), else ``"not a regular file"``.

    Examples
    --------
    >>> import stat
    >>> file_kind(stat.S_IFIFO | 0o644)
    'a FIFO'
    """
    for test, name in ((stat.S_ISDIR, "a directory"), (stat.S_ISFIFO, "a FIFO"),
                       (stat.S_ISSOCK, "a socket"), (stat.S_ISCHR, "a character device"),
                       (stat.S_ISBLK, "a block device"), (stat.S_ISLNK, "a link")):
        if test(mode):
            return name
    return "not a regular file"


def new_file_mode() -> int:
    """The permission bits a new file gets from ``open()``: ``0o666 & ~umask``.

    Examples
    --------
    >>> import os
    >>> old = os.umask(0o027)
    >>> oct(new_file_mode())
    '0o640'
    >>> _ = os.umask(old)
    """
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def check_writable(path: str | os.PathLike, suffixes: Sequence[str] | None = None, *,
                   option: str | None = None) -> Path:
    """Check that ``path`` can be written as a regular file, without writing anything.

    Parameters
    ----------
    path : str or PathLike
        The file to write. A symbolic link is followed to its (final) target.
    suffixes : sequence of str, optional
        Accepted file-name endings, e.g. ``(".md", ".html")``, compared without regard
        to case; ``None`` accepts any name.
    option : str, optional
        The command-line option that gave ``path`` (``"-o"``), named in error messages.

    Returns
    -------
    Path
        The file that will be written: ``path`` itself, or the target of the link.

    Raises
    ------
    MachineError
        A suffix not in ``suffixes``; ``path`` names a directory or exists and is not a
        regular file (FIFO, device, socket, a link loop); its folder does not exist, is
        not a folder or is not writable; ``path`` lies inside the installed package or
        is the same file as an input declared by :func:`set_inputs`.

    Examples
    --------
    >>> check_writable("report.pdf", (".md", ".html"), option="--report")
    Traceback (most recent call last):
    ...
    reconkin.errors.MachineError: --report report.pdf: expected a file name ending in .md or .html
    """
    label = _label(path, option)
    text = os.fspath(path)
    if not text:
        raise MachineError(f"{option or 'output'}: empty file name")
    if text.endswith(os.sep) or (os.altsep and text.endswith(os.altsep)):
        raise MachineError(f"{label}: is a directory, expected a file name")
    target = Path(os.path.realpath(text))
    try:
        st = os.lstat(target)
    except FileNotFoundError:
        st = None
    except NotADirectoryError:
        raise MachineError(f"{label}: {target.parent} is not a folder") from None
    except OSError as exc:
        raise MachineError(f"{label}: cannot write: {exc.strerror or exc}") from None
    if st is not None:
        if stat.S_ISDIR(st.st_mode):
            raise MachineError(f"{label}: is a directory, expected a file name")
        if not stat.S_ISREG(st.st_mode):
            raise MachineError(f"{label}: not a regular file")
    _refuse_inputs(target, label)
    if suffixes is not None:
        wanted = tuple(s.lower() for s in suffixes)
        if Path(text).suffix.lower() not in wanted:
            names = (" or ".join(suffixes) if len(suffixes) <= 2
                     else ", ".join(suffixes[:-1]) + " or " + suffixes[-1])
            raise MachineError(f"{label}: expected a file name ending in {names}")
    folder = target.parent
    if not folder.exists():
        raise MachineError(f"{label}: folder {folder} does not exist")
    if not folder.is_dir():
        raise MachineError(f"{label}: {folder} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise MachineError(f"{label}: folder {folder} is not writable")
    return target


class _Pending:
    """A temporary file written and waiting to be renamed over its target."""

    def __init__(self, path: str | os.PathLike, target: Path, option: str | None) -> None:
        self.label = _label(path, option)
        self.target = target
        self.tmp: str | None = None

    def write(self, write_fn: WriteFn) -> None:
        try:
            mode = (stat.S_IMODE(os.stat(self.target).st_mode) if self.target.exists()
                    else new_file_mode())
            fd, self.tmp = tempfile.mkstemp(dir=self.target.parent,
                                            prefix=f".{self.target.name}.",
                                            suffix=f".tmp{self.target.suffix}")
            os.close(fd)
            write_fn(self.tmp)
            os.chmod(self.tmp, mode)
        except OSError as exc:
            raise MachineError(f"{self.label}: cannot write: {exc.strerror or exc}") from None

    def commit(self) -> None:
        try:
            os.replace(self.tmp, self.target)
        except OSError as exc:
            raise MachineError(f"{self.label}: cannot write: {exc.strerror or exc}") from None
        self.tmp = None

    def discard(self) -> None:
        if self.tmp is not None:
            try:
                os.unlink(self.tmp)
            except FileNotFoundError:
                pass
            self.tmp = None


def write_all(items: Iterable[tuple[str | os.PathLike, WriteFn]], *,
              option: str | Sequence[str | None] | None = None) -> list[Path]:
    """Write several files: check all, write all to temporary files, then rename all.

    An error while checking or writing leaves every target as it was and no temporary
    file. (A failure of a rename itself — rare: the temporaries sit in the targets'
    folders — can leave the files renamed before it written.)

    Parameters
    ----------
    items : iterable of (path, write_fn)
        ``write_fn(name)`` writes the whole content to the file ``name`` (a temporary
        file with the same suffix as the target). Written and renamed in this order.
    option : str or sequence of str, optional
        The option(s) that named the paths, for error messages (one per item, or one
        for all).

    Returns
    -------
    list of Path
        The files written (the targets of links).

    Raises
    ------
    MachineError
        See :func:`check_writable`; also two items naming the same file, and any
        ``OSError`` while writing (one line naming the path).
    """
    items = list(items)
    options = (list(option) if isinstance(option, (list, tuple))
               else [option] * len(items))
    if len(options) != len(items):
        raise ValueError("write_all: one option per item")
    pending: list[_Pending] = []
    seen: dict[Path, str] = {}
    for (path, _), opt in zip(items, options):
        target = check_writable(path, option=opt)
        if target in seen:
            raise MachineError(f"{_label(path, opt)}: the same file as {seen[target]}")
        seen[target] = _label(path, opt)
        pending.append(_Pending(path, target, opt))
    try:
        for p, (_, write_fn) in zip(pending, items):
            p.write(write_fn)
        for p in pending:
            p.commit()
    finally:
        for p in pending:
            p.discard()
    return [p.target for p in pending]


def atomic_write(path: str | os.PathLike, write_fn: WriteFn, *,
                 option: str | None = None) -> Path:
    """Write one file atomically: ``write_fn(name)`` writes a temporary file, renamed
    over ``path`` (or the target of the link ``path``) once complete.

    Returns
    -------
    Path
        The file written.

    Raises
    ------
    MachineError
        See :func:`check_writable`; any ``OSError`` while writing.
    """
    return write_all([(path, write_fn)], option=option)[0]


def atomic_write_bytes(path: str | os.PathLike, data: bytes, *,
                       option: str | None = None) -> Path:
    """Write ``data`` to ``path`` atomically (see :func:`atomic_write`)."""
    return atomic_write(path, lambda name: Path(name).write_bytes(data), option=option)


def atomic_write_text(path: str | os.PathLike, text: str, *, encoding: str = "utf-8",
                      option: str | None = None) -> Path:
    """Write ``text`` to ``path`` atomically (see :func:`atomic_write`)."""
    return atomic_write_bytes(path, text.encode(encoding), option=option)
