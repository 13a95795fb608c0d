"""A progress bar for long work: count, rate and ETA, drawn with rich on stderr.

Examples
--------
>>> with progress_bar(3, "demo", enabled=False) as bar:
...     for _ in range(3):
...         bar.advance()
...     bar.completed
3
"""

from __future__ import annotations

import sys
from contextlib import contextmanager
from typing import Iterator

__all__ = ["ProgressBar", "progress_bar"]


class ProgressBar:
    """A handle on one running bar (see :func:`progress_bar`).

    Attributes
    ----------
    total : int
        Steps expected.
    completed : int
        Steps done so far.
    """

    def __init__(self, total: int, progress=None, task_id=None) -> None:
        self.total = total
        self.completed = 0
        self._progress = progress
        self._task = task_id

    def advance(self, steps: int = 1) -> None:
        """Count ``steps`` more steps done."""
        self.completed += steps
        if self._progress is not None:
            self._progress.update(self._task, advance=steps)

    def describe(self, text: str) -> None:
        """Change the label shown before the bar."""
        if self._progress is not None:
            self._progress.update(self._task, description=text)


def _rate_column():
    from rich.progress import ProgressColumn
    from rich.text import Text

    class RateColumn(ProgressColumn):
        """Steps per second, or seconds per step when slower than one a second."""

        def render(self, task) -> Text:
            speed = task.finished_speed or task.speed
            if not speed:
                return Text("-- /s", style="progress.data.speed")
            if speed >= 1:
                return Text(f"{speed:.1f} /s", style="progress.data.speed")
            return Text(f"{1 / speed:.1f} s each", style="progress.data.speed")

    return RateColumn()


@contextmanager
def progress_bar(total: int, description: str, *, enabled: bool | None = None,
                 unit: str = "") -> Iterator[ProgressBar]:
    """A progress bar on stderr with done/total, rate and time remaining.

    Parameters
    ----------
    total : int
        Steps expected.
    description : str
        Label before the bar.
    enabled : bool, optional
        Draw it (True), not at all (False), or only when stderr is a terminal (None,
        the default).
    unit : str
        Shown after the count, e.g. ``"structures"``.

    Yields
    ------
    ProgressBar
        Call :meth:`ProgressBar.advance` per step done.
    """
    if enabled is None:
        enabled = sys.stderr.isatty()
    if not enabled:
        yield ProgressBar(total)
        return
    from rich.console import Console
    from rich.progress import (BarColumn, MofNCompleteColumn, Progress, TextColumn,
                               TimeElapsedColumn, TimeRemainingColumn)
    columns = [TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn()]
    if unit:
        columns.append(TextColumn(unit))
    columns += [_rate_column(), TimeElapsedColumn(), TextColumn("ETA"),
                TimeRemainingColumn()]
    with Progress(*columns, console=Console(stderr=True), transient=False) as progress:
        task_id = progress.add_task(description, total=total)
        yield ProgressBar(total, progress, task_id)
