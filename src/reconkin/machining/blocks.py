"""What the post-processor reports and where a block is on the CL data: the
:class:`PostEvent` and :func:`at` (the programmed tip and tool axis at a fractional
CL index), shared by :mod:`~reconkin.machining.post` and
:mod:`~reconkin.machining.feeds`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["PostEvent", "at"]


@dataclass(frozen=True)
class PostEvent:
    """Something the post-processor did or met: ``kind`` (``"pole"``, ``"rewind"``,
    ``"branch-change"``, ``"feed-limited"``, ``"not-reached"``), the first and last
    block (0-based), the axes concerned, one line of detail."""

    kind: str
    first: int
    last: int
    axes: tuple
    detail: str

    def as_dict(self, base: int = 0) -> dict:
        return {"kind": self.kind, "first": self.first + base, "last": self.last + base,
                "axes": list(self.axes), "detail": self.detail}


def at(Ts: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The programmed tip and axis at fractional CL indices ``s``."""
    i = np.clip(np.floor(s).astype(int), 0, len(Ts) - 1)
    j = np.clip(i + 1, 0, len(Ts) - 1)
    f = (s - i)[:, None]
    p = Ts[i, :3, 3] * (1 - f) + Ts[j, :3, 3] * f
    z = Ts[i, :3, 2] * (1 - f) + Ts[j, :3, 2] * f
    return p, z / np.linalg.norm(z, axis=1, keepdims=True)
