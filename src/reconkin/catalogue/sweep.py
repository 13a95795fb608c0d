"""The sweep that fills a catalogue: a local process pool, or a Dask cluster.

:func:`build` enumerates the structures, skips those whose rows are present already,
analyses the rest on worker processes (:class:`~reconkin.catalogue.worker.Sandbox`) and
writes their rows in transactions as they arrive. Interrupt it at any point (Ctrl-C,
``kill -9``, a crash) and run it again: it analyses only what is missing, and every
structure ends up present exactly once. A file that cannot be used or written is
refused before anything is analysed; Ctrl-C raises :class:`BuildInterrupted`, which
says how many rows the file holds.

A structure whose worker process died, or that failed because of the environment
(:func:`~reconkin.catalogue.worker.environment_failure`, or no worker process of
:mod:`.pool` would start), or that timed out, is tried
once more at the end of the run, in fresh worker processes (a timeout with
:data:`TIMEOUT_RETRY_FACTOR` times its limit). A failure of the environment is never
stored, even then: the summary's ``not_stored`` names those structures, and the next
run tries them again. The local pool is :mod:`.pool`, the Dask path
:mod:`.cluster`; this module chooses one, resumes, and commits the records with progress.

Examples
--------
>>> import os, tempfile
>>> db = os.path.join(tempfile.mkdtemp(), "c.sqlite")
>>> s = build(db, types="TTT", family="cnc", workers=1, limit=2, progress=False)
>>> s.added, s.statuses
(2, {'ok': 2})
>>> build(db, types="TTT", family="cnc", workers=1, limit=2, progress=False).added
0
"""

from __future__ import annotations

import itertools
import math
import os
import random
import sys
import time
from contextlib import closing
from dataclasses import dataclass, field
from typing import Any, Callable, ContextManager, Iterable, Iterator, Sequence

from ..support.display import one_line
from ..errors import MachineError
from ..support.files import check_writable
from ..support.progress import progress_bar
from .analysis import model_of
from .cluster import dask_client, run_dask
from .pool import default_workers, run_local
from .store import STATUSES, Catalogue, check_file
from .structures import DEFAULT_TEMPLATE, GeometryTemplate, Structure, structures
from .worker import DEFAULT_GRACE

__all__ = ["build", "run_sweep", "attempts", "BuildSummary", "BuildInterrupted", "run_local",
           "run_dask", "dask_client", "default_workers", "check_db_writable", "check_options",
           "DEFAULT_TIME_LIMIT", "DEFAULT_CONNECT_TIMEOUT", "MAX_TIME_LIMIT", "MAX_CONNECT_TIMEOUT", "MAX_WORKERS",
           "PROGRESS_LINE_SECONDS", "TIMEOUT_RETRY_FACTOR"]

#: Seconds one structure may take before it is stored as ``timeout``.
DEFAULT_TIME_LIMIT = 60.0
#: Seconds to wait for a Dask scheduler to answer.
DEFAULT_CONNECT_TIMEOUT = 5.0
#: Largest ``--time-limit`` (seconds): about 11.6 days.
MAX_TIME_LIMIT = 1e6
#: Largest ``--connect-timeout`` (seconds): a day.
MAX_CONNECT_TIMEOUT = 86400.0
#: Most local worker processes (each one a Python with SymPy, ~100 MB).
MAX_WORKERS = 256
#: Seconds between progress lines when stderr is not a terminal.
PROGRESS_LINE_SECONDS = 30.0
#: A structure that timed out is tried again at the end of the run with this many times
#: its time limit (at most :data:`MAX_TIME_LIMIT`): under load (other processes, the
#: other workers) a structure of a few seconds can pass a limit of a minute.
TIMEOUT_RETRY_FACTOR = 2.0
_ORDER_SEED = 20140101          # the order in which a build analyses its structures


@dataclass
class BuildSummary:
    """What a :func:`build` did.

    Attributes
    ----------
    selected : int
        Structures the filters selected.
    present : int
        Of those, rows already in the catalogue and not retried.
    added : int
        Rows written by this run.
    statuses : dict
        Status counts of the rows written by this run.
    elapsed : float
        Seconds.
    executor : str
        ``"local:N"`` or ``"dask:ADDRESS"``.
    unfinished : dict
        Selected structures stored as ``timeout`` or ``error`` after the build, by
        status (empty when every selected structure is ``ok``).
    not_stored : dict
        Structures that this run could not work on because of the environment (see
        :func:`~reconkin.catalogue.worker.environment_failure`), twice: code -> the
        message. Nothing is stored for them; the next run tries them again.
    retried : int
        Structures this run tried twice (see :func:`attempts`).
    """

    selected: int
    present: int
    added: int = 0
    statuses: dict = field(default_factory=dict)
    elapsed: float = 0.0
    executor: str = ""
    unfinished: dict = field(default_factory=dict)
    not_stored: dict = field(default_factory=dict)
    retried: int = 0

    def to_json(self) -> dict:
        """The summary as a JSON-ready dict."""
        return {"selected": self.selected, "present": self.present, "added": self.added,
                "statuses": self.statuses, "elapsed": self.elapsed, "executor": self.executor,
                "unfinished": self.unfinished, "not_stored": self.not_stored,
                "retried": self.retried}

    def unfinished_message(self, verb: str, command: str, see: str = "",
                           kept: bool = True) -> str:
        """One line saying how many selected structures are not done (``verb`` + "d")
        and what does them, or ``""`` if none: those stored as ``timeout`` or ``error``
        (``--retry`` does them again; ``see`` follows their counts) and those not
        stored (any run does them). ``kept=False``: the file is not kept (no
        ``--retry`` then: every run does them all).

        Examples
        --------
        >>> s = BuildSummary(selected=4, present=0, unfinished={"timeout": 1},
        ...                  not_stored={"TTT": "OSError: rk_1.so: file too short"})
        >>> print(s.unfinished_message("evaluate", "'reconkin select'"))
        2 of the 4 selected structures are not evaluated: 1 stored as timeout, 1 not stored (the failure is this machine's, not the structure's: OSError: rk_1.so: file too short); run 'reconkin select' again with --retry timeout once the failure is mended to evaluate them again
        >>> BuildSummary(selected=4, present=4).unfinished_message("analyse", "the build")
        ''
        """
        stored = sorted(self.unfinished.items())
        n = sum(self.unfinished.values()) + len(self.not_stored)
        if not n:
            return ""
        ended = "stored as" if kept else "ended as"
        parts = [", ".join(f"{k} {ended} {st}" for st, k in stored) + see] if stored else []
        if self.not_stored:
            why = one_line(next(iter(self.not_stored.values())), 200)
            parts.append(f"{len(self.not_stored)} not stored (the failure is this "
                         f"machine's, not the structure's: {why})")
        retry = "".join(f" --retry {st}" for st, _ in stored) if kept else ""
        how = (f" with{retry}" if retry else "") + \
            (" once the failure is mended" if self.not_stored else "")
        return (f"{n} of the {self.selected} selected structures are not {verb}d: "
                f"{', '.join(parts)}; run {command} again{how} to {verb} them again")


def _task(s: Structure, template: GeometryTemplate, time_limit: float) -> dict:
    return {"code": s.code, "model": model_of(s), "template": template.to_json(),
            "time_limit": float(time_limit)}


class BuildInterrupted(KeyboardInterrupt):
    """A :func:`build` stopped by Ctrl-C (SIGINT): what the catalogue holds then.

    Attributes
    ----------
    db : str
        The catalogue file.
    stored : int or None
        Rows in the file after the interruption (None: not known).
    started : bool
        False if the interruption came before the file was opened.
    summary : BuildSummary
        What the build did until then (``added``: rows it wrote).
    """

    def __init__(self, db: str, stored: int | None, summary: "BuildSummary",
                 started: bool = True) -> None:
        super().__init__(db)
        self.db = db
        self.stored = stored
        self.summary = summary
        self.started = started

    @property
    def message(self) -> str:
        """One line: how many rows are stored, and that running again resumes."""
        if not self.started:
            return (f"interrupted before any structure was analysed; {self.db} holds no "
                    f"new row; run the same command again to start")
        added = f"{self.summary.added} added by this run"
        held = (f"interrupted ({added})" if self.stored is None else
                f"interrupted: {self.db} holds {self.stored} structures ({added})")
        return f"{held}; run the same command again to resume"


def check_options(time_limit: float, workers: int | None, limit: int | None,
                  retry: tuple, connect_timeout: float) -> None:
    """Check the options of a sweep (``--retry``, ``--time-limit``, ``--workers``,
    ``--limit``, ``--connect-timeout``): a one-line MachineError naming the first one
    out of range."""
    for st in retry:
        if st not in STATUSES or st == "ok":
            raise MachineError(f"--retry {st!r}: expected 'timeout' or 'error'")
    if (isinstance(time_limit, bool) or not isinstance(time_limit, (int, float))
            or not math.isfinite(time_limit) or not 0 < time_limit <= MAX_TIME_LIMIT):
        raise MachineError(f"--time-limit must be a positive number of seconds up to "
                           f"{MAX_TIME_LIMIT:g}, got {time_limit!r}")
    if workers is not None and (isinstance(workers, bool) or not isinstance(workers, int)
                                or not 1 <= workers <= MAX_WORKERS):
        raise MachineError(f"--workers must be an integer from 1 to {MAX_WORKERS}, got "
                           f"{workers!r}")
    if limit is not None and (isinstance(limit, bool) or not isinstance(limit, int)
                              or limit < 0):
        raise MachineError(f"--limit must be >= 0, got {limit!r}")
    if not (math.isfinite(connect_timeout) and 0 < connect_timeout <= MAX_CONNECT_TIMEOUT):
        raise MachineError(f"--connect-timeout must be a positive number of seconds up to "
                           f"{MAX_CONNECT_TIMEOUT:g}, got {connect_timeout!r}")


def check_db_writable(db: str | os.PathLike) -> None:
    """Refuse, before any analysis, a catalogue file or folder that cannot be written.

    SQLite writes the file itself and a ``-journal`` file beside it, so both the file
    (if it exists) and its folder must be writable.

    Raises
    ------
    MachineError
        One line naming the file or the folder.
    """
    target = check_writable(db, option="--db")
    if target.exists() and not os.access(target, os.W_OK):
        raise MachineError(f"--db {os.fspath(db)}: the file is read-only; nothing was "
                           f"analysed")


def build(db: str | os.PathLike, *, types: str | Sequence[str] | None = None,
          family: str | None = None, workers: int | None = None, dask: str | None = None,
          time_limit: float = DEFAULT_TIME_LIMIT, template: GeometryTemplate = DEFAULT_TEMPLATE,
          retry: Iterable[str] = (), limit: int | None = None, grace: float = DEFAULT_GRACE,
          connect_timeout: float = DEFAULT_CONNECT_TIMEOUT, progress: bool | None = None,
          batch_seconds: float = 1.0, progress_every: float = PROGRESS_LINE_SECONDS
          ) -> BuildSummary:
    """Fill (or complete) the catalogue ``db`` with the CNC-R GKM's structures.

    Parameters
    ----------
    db : path-like
        The SQLite file; created if missing or empty; a foreign, damaged or read-only
        file (or folder) is refused before anything is analysed.
    types, family
        Filters of :func:`~reconkin.catalogue.structures.structures` (a subset).
    workers : int, optional
        Local worker processes (default: all cores, at most :data:`MAX_WORKERS`), or the
        size of ``dask="local"``.
    dask : str, optional
        Run on Dask: a scheduler address, or ``"local"`` for a LocalCluster.
    time_limit : float
        Seconds per structure (default :data:`DEFAULT_TIME_LIMIT`, at most
        :data:`MAX_TIME_LIMIT`); a structure that takes longer is stored with status
        ``timeout``.
    template : GeometryTemplate
        The geometry template; must match the catalogue's.
    retry : iterable of {"timeout", "error"}
        Analyse again the rows with these statuses (their rows are replaced).
    limit : int, optional
        Take only the first ``limit`` selected structures.
    grace : float
        Seconds past the limit before a worker that does not answer is killed.
    connect_timeout : float
        Seconds to wait for a Dask scheduler.
    progress : bool, optional
        Show progress on stderr: a bar on a terminal, else a line every
        ``progress_every`` seconds (None or True, the default None); False: none.
    batch_seconds : float
        Rows are committed at least this often (each commit is one transaction).
    progress_every : float
        Seconds between progress lines when stderr is not a terminal.

    Returns
    -------
    BuildSummary
        ``unfinished`` counts the selected structures stored as ``timeout`` or
        ``error`` after the build.

    Raises
    ------
    MachineError
        Bad options; the file refused (see :func:`~reconkin.catalogue.integrity.check_file`,
        :func:`check_db_writable`); the file could not be written during the build.
    BuildInterrupted
        Ctrl-C: what was analysed until then is stored (rerun to resume).

    Notes
    -----
    The structures are analysed in a fixed pseudo-random order (the same for every run),
    not in enumeration order, which puts the heaviest block (RRR) first: so the rate of
    the recent completions, and the ETA, are representative from the start.
    """
    start = time.perf_counter()
    retry = tuple(retry)
    check_options(time_limit, workers, limit, retry, connect_timeout)
    selected = list(itertools.islice(structures(types=types, family=family),
                                     None if limit is None else min(limit, sys.maxsize)))
    check_file(db, create=True)           # refuse a foreign file before anything else
    check_db_writable(db)                 # and one that cannot be written
    summary = BuildSummary(selected=len(selected), present=0)

    def plan(cat: Catalogue) -> tuple[list[dict], set[str]]:
        present = cat.codes()
        again = cat.codes(retry) if retry else set()
        todo = [s for s in selected if s.code not in present or s.code in again]
        random.Random(_ORDER_SEED).shuffle(todo)       # see Notes
        summary.present = len(selected) - len(todo)
        return [_task(s, template, time_limit) for s in todo], again

    def finish(cat: Catalogue) -> None:
        summary.unfinished = cat.counts({s.code for s in selected})
        summary.unfinished.pop("ok", None)

    run_sweep(db, lambda: Catalogue.open(db, create=True, model="cnc-r", template=template),
              plan, lambda cat, recs, replace: cat.insert(recs, time_limit, replace=replace),
              summary, workers=workers, dask=dask, grace=grace,
              connect_timeout=connect_timeout, progress=progress, label="catalogue",
              batch_seconds=batch_seconds, progress_every=progress_every, finish=finish)
    summary.elapsed = time.perf_counter() - start
    return summary


def run_sweep(db: str | os.PathLike, open_store: Callable[[], ContextManager[Any]],
              plan: Callable[[Any], tuple[list[dict], set[str]]],
              insert: Callable[[Any, list[dict], bool], int], summary: BuildSummary, *,
              workers: int | None, dask: str | None, grace: float, connect_timeout: float,
              progress: bool | None, label: str, batch_seconds: float,
              progress_every: float, finish: Callable[[Any], None] | None = None) -> None:
    """The resumable sweep that :func:`build` and :func:`reconkin.select.sweep` share.

    Connects to Dask (if ``dask``), opens the file (``open_store()``, a context manager
    whose value has ``len``), asks ``plan(store)`` for the tasks still to do and the
    codes whose rows they replace, runs the tasks on the local pool (``workers``) or
    Dask (:func:`attempts`: some twice), and commits the records in batches as they
    arrive (``insert(store, records, replace)`` returns the rows added), with progress
    labelled ``label``; then ``finish(store)``. ``summary`` counts what is done
    (``added``, ``statuses``, ``executor``, ``not_stored``).

    Raises
    ------
    MachineError
        From any of these steps.
    BuildInterrupted
        Ctrl-C: what was done until then is stored (rerun to resume).
    """
    client = cluster = None
    store = None
    try:
        if dask is not None:
            client, cluster = dask_client(dask, workers, connect_timeout)
        with open_store() as store:
            tasks, again = plan(store)
            if client is not None:
                summary.executor = f"dask:{dask}"
                records = attempts(tasks, lambda ts: run_dask(ts, client, grace))
            else:
                n = workers or default_workers()
                summary.executor = f"local:{n}"
                records = attempts(tasks, lambda ts: run_local(ts, n, grace))
            try:
                _write(store, records, len(tasks), again, insert, summary, progress,
                       batch_seconds, progress_every, label)
            except KeyboardInterrupt:
                raise BuildInterrupted(os.fspath(db), _rows_in(store), summary) from None
            if finish is not None:
                finish(store)
    except BuildInterrupted:
        raise
    except KeyboardInterrupt:
        raise BuildInterrupted(os.fspath(db), None if store is None else _rows_in(store),
                               summary, started=store is not None) from None
    finally:
        if client is not None:
            client.close()
        if cluster is not None:
            cluster.close()


def attempts(tasks: Sequence[dict], execute: Callable[[Sequence[dict]], Iterator[dict]]
             ) -> Iterator[dict]:
    """The last record of each task, run by ``execute(tasks)`` (an iterator of records).

    A task whose record is a ``timeout``, or has a ``cause`` (its worker process died,
    or the environment failed), is run once more after all the others, in a second
    ``execute`` (fresh worker processes), a timeout with :data:`TIMEOUT_RETRY_FACTOR`
    times its limit. The record of that second try is the last: it has ``tries`` (2)
    and ``time_limit``, and if it failed again its message says it was tried twice.
    """
    if not tasks:
        return
    by_code = {t["code"]: t for t in tasks}
    first: dict[str, dict] = {}                 # code -> the record of its first try
    again: dict[str, dict] = {}                 # code -> the task of its second try
    with closing(execute(tasks)) as records:
        for rec in records:
            task = _second_try(by_code[rec["code"]], rec)
            if task is None:
                yield rec
            else:
                first[rec["code"]], again[rec["code"]] = rec, task
    if not again:
        return
    with closing(execute(list(again.values()))) as records:
        for rec in records:
            yield _last(rec, first[rec["code"]], again[rec["code"]])


def _second_try(task: dict, rec: dict) -> dict | None:
    """The task to run again after its record ``rec``, or None if ``rec`` is its last."""
    if rec["status"] == "timeout":
        limit = min(float(task["time_limit"]) * TIMEOUT_RETRY_FACTOR, MAX_TIME_LIMIT)
        return dict(task, time_limit=limit)
    return task if rec.get("cause") is not None else None


def _last(rec: dict, first: dict, task: dict) -> dict:
    """The record of a second try of ``task`` (whose first record was ``first``)."""
    rec["tries"], rec["time_limit"] = 2, task["time_limit"]
    if rec["status"] != "ok" and rec.get("cause") != "environment":
        how = (f"with {TIMEOUT_RETRY_FACTOR:g} times the time limit"
               if first["status"] == "timeout" else "in a fresh worker process")
        rec["message"] = f"tried twice, the second time {how}: {rec.get('message')}"
    return rec


def _rows_in(store) -> int | None:
    """Rows in the file, or None if they cannot be counted now."""
    try:
        return len(store)
    except MachineError:
        return None


def _write(store, records: Iterator[dict], total: int, again: set[str],
           insert: Callable[[Any, list[dict], bool], int], summary: BuildSummary,
           progress: bool | None, batch_seconds: float,
           progress_every: float = PROGRESS_LINE_SECONDS, label: str = "catalogue") -> None:
    """Commit records in batches as they arrive; flush what is there on interruption.

    A record whose ``cause`` is ``"environment"`` is not a result: it is never written,
    only named in ``summary.not_stored``. A failed commit (a :class:`MachineError`: disk
    full, file locked) stops the build: the workers are stopped and the rows not yet
    committed are lost, those committed before stay.
    """
    batch: list[dict] = []
    last = time.monotonic()

    def flush() -> None:
        nonlocal batch, last
        fresh = [r for r in batch if r["code"] not in again]
        retried = [r for r in batch if r["code"] in again]
        summary.added += insert(store, fresh, False) if fresh else 0
        summary.added += insert(store, retried, True) if retried else 0
        again.difference_update(r["code"] for r in retried)
        batch, last = [], time.monotonic()

    failed = False
    try:
        with progress_bar(total, label, enabled=progress, unit="structures",
                          lines_every=progress_every) as bar:
            for rec in records:
                bar.advance()
                summary.retried += rec.get("tries", 1) > 1
                if rec.get("cause") == "environment":
                    summary.not_stored[rec["code"]] = rec.get("message")
                    continue
                batch.append(rec)
                summary.statuses[rec["status"]] = summary.statuses.get(rec["status"], 0) + 1
                if time.monotonic() - last >= batch_seconds:
                    flush()
    except MachineError:
        failed = True
        raise
    finally:
        close = getattr(records, "close", None)
        if close is not None:
            close()                      # stop the workers before the last commit
        if batch and not failed:
            flush()
