"""Progress of long work: count, rate and ETA, on stderr.

On a terminal, a bar drawn with rich. Elsewhere (a log file, a pipe, a batch job), with
``lines_every`` given, one plain line every so many seconds::

    catalogue: 512/3072 structures (17%), 6.1 /s, elapsed 1:24, ETA 7:00

The rate and the ETA come from the *recent* completions (:class:`RateEstimate`): the
last ``window`` steps, timed from the first completion on, so neither the start-up
before the first step nor a slow beginning dominates them.

Examples
--------
>>> with progress_bar(3, "demo", enabled=False) as bar:
...     for _ in range(3):
...         bar.advance()
...     bar.completed
3
"""

from __future__ import annotations

import collections
import sys
import time
from contextlib import contextmanager
from typing import Callable, Iterator, TextIO

__all__ = ["ProgressBar", "RateEstimate", "progress_bar", "format_duration"]


def format_duration(seconds: float | None) -> str:
    """``H:MM:SS`` or ``M:SS``; ``--:--`` when unknown.

    Examples
    --------
    >>> format_duration(75), format_duration(3725), format_duration(None)
    ('1:15', '1:02:05', '--:--')
    """
    if seconds is None or seconds != seconds or seconds < 0 or seconds > 1e8:
        return "--:--"
    s = int(round(seconds))
    h, rest = divmod(s, 3600)
    m, s = divmod(rest, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


class RateEstimate:
    """Steps per second over the recent completions, and the time left.

    Parameters
    ----------
    total : int
        Steps expected.
    window : int, optional
        How many recent completions the rate is measured over (default: 10 % of
        ``total``, at least 8 and at most 200).
    min_steps : int
        No estimate before this many completions (default 3).
    clock : callable
        Seconds, monotonic (default :func:`time.monotonic`).

    Notes
    -----
    The rate is ``k / (now - t₀)`` where ``t₀`` is the time of the oldest of the last
    ``k + 1`` completions (``k ≤ window``): time before the first completion (starting
    processes, importing) never counts, and a stall since the last completion lowers
    the rate as it should.

    Examples
    --------
    >>> t = [0.0]
    >>> r = RateEstimate(100, clock=lambda: t[0])
    >>> for k in range(1, 11):          # 30 s of start-up, then one step a second
    ...     t[0] = 30.0 + k
    ...     r.advance()
    >>> r.rate(), r.eta()
    (1.0, 90.0)
    """

    def __init__(self, total: int, window: int | None = None, min_steps: int = 3,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self.total = total
        self.window = window or max(8, min(200, total // 10))
        self.min_steps = min_steps
        self.clock = clock
        self.completed = 0
        self._times: collections.deque = collections.deque(maxlen=self.window + 1)

    def advance(self, steps: int = 1) -> None:
        """Count ``steps`` completions now."""
        now = self.clock()
        self.completed += steps
        for _ in range(min(steps, self.window + 1)):
            self._times.append(now)

    def rate(self) -> float | None:
        """Steps per second, or None before ``min_steps`` completions (once all are done:
        the rate up to the last one)."""
        done = self.completed >= self.total
        if len(self._times) < 2 or (self.completed < self.min_steps and not done):
            return None
        span = (self._times[-1] if done else self.clock()) - self._times[0]
        return (len(self._times) - 1) / span if span > 0 else None

    def eta(self) -> float | None:
        """Seconds left at the current rate (0 when done), or None if unknown."""
        if self.completed >= self.total:
            return 0.0
        rate = self.rate()
        return None if not rate else (self.total - self.completed) / rate


def _format_rate(rate: float | None) -> str:
    if not rate:
        return "-- /s"
    return f"{rate:.1f} /s" if rate >= 1 else f"{1 / rate:.1f} s each"


class ProgressBar:
    """A handle on one running bar (see :func:`progress_bar`).

    Attributes
    ----------
    total : int
        Steps expected.
    completed : int
        Steps done so far.
    estimate : RateEstimate
        The rate and time left.
    """

    def __init__(self, total: int, progress=None, task_id=None, *,
                 lines: "_Lines | None" = None) -> None:
        self.total = total
        self.completed = 0
        self.estimate = RateEstimate(total)
        self._progress = progress
        self._task = task_id
        self._lines = lines

    def advance(self, steps: int = 1) -> None:
        """Count ``steps`` more steps done."""
        self.completed += steps
        self.estimate.advance(steps)
        if self._progress is not None:
            self._progress.update(self._task, advance=steps)
        if self._lines is not None:
            self._lines.maybe(self)

    def describe(self, text: str) -> None:
        """Change the label shown before the bar."""
        if self._progress is not None:
            self._progress.update(self._task, description=text)
        if self._lines is not None:
            self._lines.description = text


class _Lines:
    """Plain progress lines at most every ``every`` seconds (and a last one at the end)."""

    def __init__(self, description: str, unit: str, every: float, stream: TextIO) -> None:
        self.description = description
        self.unit = unit
        self.every = every
        self.stream = stream
        self.start = time.monotonic()
        self.last = self.start
        self.printed_at = -1

    def line(self, bar: ProgressBar) -> str:
        pct = f" ({100 * bar.completed // bar.total}%)" if bar.total else ""
        unit = f" {self.unit}" if self.unit else ""
        return (f"{self.description}: {bar.completed}/{bar.total}{unit}{pct}, "
                f"{_format_rate(bar.estimate.rate())}, elapsed "
                f"{format_duration(time.monotonic() - self.start)}, ETA "
                f"{format_duration(bar.estimate.eta())}")

    def maybe(self, bar: ProgressBar) -> None:
        now = time.monotonic()
        if now - self.last >= self.every:
            self.emit(bar)

    def emit(self, bar: ProgressBar) -> None:
        print(self.line(bar), file=self.stream, flush=True)
        self.last = time.monotonic()
        self.printed_at = bar.completed


def _rich_columns():
    from rich.progress import ProgressColumn
    from rich.text import Text

    class RateColumn(ProgressColumn):
        """Steps per second over the recent completions (seconds per step when slower)."""

        def render(self, task) -> Text:
            est = task.fields.get("estimate")
            return Text(_format_rate(est.rate() if est else None),
                        style="progress.data.speed")

    class EtaColumn(ProgressColumn):
        """Time left at the recent rate."""

        max_refresh = 0.5

        def render(self, task) -> Text:
            est = task.fields.get("estimate")
            return Text(format_duration(est.eta() if est else None),
                        style="progress.remaining")

    return RateColumn(), EtaColumn()


@contextmanager
def progress_bar(total: int, description: str, *, enabled: bool | None = None,
                 unit: str = "", lines_every: float | None = None,
                 stream: TextIO | None = None) -> Iterator[ProgressBar]:
    """Progress on stderr with done/total, rate and time remaining.

    Parameters
    ----------
    total : int
        Steps expected.
    description : str
        Label before the bar.
    enabled : bool, optional
        Show progress (True), not at all (False), or only when stderr is a terminal
        (None, the default) — or, with ``lines_every``, as plain lines when it is not.
    unit : str
        Shown after the count, e.g. ``"structures"``.
    lines_every : float, optional
        When stderr is not a terminal and ``enabled`` is not False: print one line every
        ``lines_every`` seconds (at a step; none when nothing finished since) and one at
        the end. Without it nothing is shown there.
    stream : file, optional
        Where lines go (default ``sys.stderr``); the bar is always on stderr.

    Yields
    ------
    ProgressBar
        Call :meth:`ProgressBar.advance` per step done.
    """
    tty = sys.stderr.isatty()
    if enabled is False or (not tty and enabled is None and lines_every is None):
        yield ProgressBar(total)
        return
    if not tty and lines_every is not None:
        lines = _Lines(description, unit, lines_every, stream or sys.stderr)
        bar = ProgressBar(total, lines=lines)
        yield bar
        if bar.completed != lines.printed_at and bar.completed:
            lines.emit(bar)
        return
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn)
    rate, eta = _rich_columns()
    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn()]
    if unit:
        columns.append(TextColumn(unit))
    columns += [rate, TimeElapsedColumn(), TextColumn("ETA"), eta]
    with Progress(*columns, console=Console(stderr=True), transient=False) as progress:
        bar = ProgressBar(total)
        bar._progress = progress
        bar._task = progress.add_task(description, total=total, estimate=bar.estimate)
        yield bar
