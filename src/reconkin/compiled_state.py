"""The compiled state of a machine: what reconkin makes from a machine once and keeps.

A :class:`~reconkin.Machine` is a value: its fields, nothing else. What the
algorithms make from it — the placements as arrays, the compiled kernels and the
fast single-call functions, the inverse kinematics context and its seed table, the
constants of the measures — lives in a :class:`Compiled` object of its own, as
Pinocchio keeps a model's workspace in a ``Data`` beside its ``Model``.
:func:`compiled` gives the one of a machine, from a cache keyed by the machine's
content: two equal machines share it, a changed one (``dataclasses.replace``) gets
its own.

* Each part is made once, on first use, by one thread (the others wait for it and
  use it); a part is never replaced, so a reader needs no lock.
* The cache keeps the compiled state of the :data:`CACHE_SIZE` machines used last;
  an older one is made again if it is needed again.
* In a child process made by ``fork`` the cache starts empty: nothing made under a
  parent's lock is shared with the child.

Examples
--------
>>> import reconkin
>>> m = reconkin.load("pa10-6c")
>>> c = reconkin.compiled(m)
>>> c is reconkin.compiled(reconkin.load("pa10-6c"))
True
>>> c.frames
(None, None)
"""

from __future__ import annotations

import os
import threading
import weakref
from collections import OrderedDict
from typing import Any, Callable

from .errors import MachineError
from .frames import placement_arrays
from .model import MachineModel

__all__ = ["Compiled", "compiled", "CACHE_SIZE", "PARTS", "forget", "on_forget"]

#: How many machines' compiled states the cache keeps (the least recently used is
#: dropped first).
CACHE_SIZE = 256

#: The parts a :class:`Compiled` holds, each made once by :meth:`Compiled.part`:
#: ``kernels`` (the kernels of each option and the reference work done, for
#: :mod:`reconkin.kernels`), ``scales`` (the
#: measures' Jacobian scales), ``ik`` (the solver context), ``seeds`` (the seed
#: tables), ``constants`` (the solver's limits and scales), ``reach``, ``free``
#: (the machine without limits), ``labels`` (how :func:`reconkin.ik.labels.labels`
#: names its branches), ``closed`` (the closed-form IK of each task,
#: :mod:`reconkin.ik.closed_form`).
PARTS = ("kernels", "scales", "ik", "seeds", "constants", "reach",
         "free", "labels", "closed")

_UNSET = object()


class Compiled:
    """The compiled state of one machine (see the module's description).

    Parameters
    ----------
    machine : Machine
        The machine it is made from; it is not kept (the parts are made from the
        machine their caller passes, which equals it).

    Attributes
    ----------
    frames : tuple
        ``(base, tool)``: the placements as read-only 4×4 arrays, None for an absent
        or identity one.
    fast_jacobian, fast_fkine : callable or None
        The compiled single-call Jacobian (vector method, base frame, of frame n's
        origin) and pose of ``q``, once the machine's compiled kernels are loaded and
        checked (:meth:`install_fast`); None before, and for a machine with a base
        or tool. Each returns None for an argument it does not take as it is (the
        checked path answers then).
    fast_measures : tuple or None
        ``(extension, L, rtol)`` for the compiled one-pose measures once loaded,
        ``()`` for a machine that never uses them (a base or tool), None before.
    """

    __slots__ = ("frames", "fast_jacobian", "fast_fkine", "fast_measures", "_parts",
                 "_locks", "_ids", "__weakref__")

    def __init__(self, machine: MachineModel) -> None:
        self.frames = placement_arrays(machine)
        self.fast_jacobian = self.fast_fkine = self.fast_measures = None
        self._parts: dict[str, Any] = {}
        self._locks = {name: threading.RLock() for name in PARTS}
        self._ids: set[int] = set()

    def install_fast(self, jacobian: Callable, fkine: Callable) -> None:
        """Set :attr:`fast_jacobian` and :attr:`fast_fkine` (once: a later call keeps
        the first functions)."""
        if self.fast_jacobian is None:
            self.fast_fkine = fkine
            self.fast_jacobian = jacobian

    def install_measures(self, value: tuple) -> None:
        """Set :attr:`fast_measures` (once)."""
        if self.fast_measures is None:
            self.fast_measures = value

    def part(self, name: str, build: Callable[[], Any]) -> Any:
        """The part ``name`` (one of :data:`PARTS`), made by ``build()`` on first use
        (once: a second thread waits for the first and gets its result).

        Raises
        ------
        MachineError
            ``name`` is not one of :data:`PARTS`.
        """
        value = self._parts.get(name, _UNSET)
        if value is not _UNSET:
            return value
        lock = self._locks.get(name)
        if lock is None:
            raise MachineError(f"unknown compiled part {name!r}; the parts are "
                               f"{', '.join(PARTS)}")
        with lock:
            value = self._parts.get(name, _UNSET)
            if value is _UNSET:
                value = self._parts[name] = build()
        return value

    def made(self) -> tuple[str, ...]:
        """The names of the parts made so far, in the order of :data:`PARTS`."""
        return tuple(name for name in PARTS if name in self._parts)

    def __repr__(self) -> str:
        return f"<Compiled: {', '.join(self.made()) or 'nothing made yet'}>"


_lock = threading.Lock()
_BY_CONTENT: "OrderedDict[tuple, Compiled]" = OrderedDict()
_BY_ID: dict[int, tuple] = {}        # id(machine) -> (weak reference, Compiled)
#: id(machine) -> Compiled, for the machine objects alive: an entry is removed when
#: its object is (by the weak reference's callback, before the id can be reused).
_STATE: dict[int, Compiled] = {}


def _content(machine: MachineModel) -> tuple:
    """The cache key: the machine's type and its fields (what ``==`` compares)."""
    return (type(machine), machine.name, machine.joints, machine.source,
            machine.length_unit, machine.angle_unit, machine.base, machine.tool,
            machine.modified)


def compiled(machine: MachineModel) -> Compiled:
    """The :class:`Compiled` state of ``machine``, made on first use and shared by
    every machine equal to it.

    Raises
    ------
    MachineError
        ``machine`` is not a machine.

    Examples
    --------
    >>> import dataclasses, reconkin
    >>> m = reconkin.load("pa10-6c")
    >>> reconkin.compiled(m) is reconkin.compiled(dataclasses.replace(m, name="other"))
    False
    """
    state = _STATE.get(id(machine))
    if state is not None:
        return state
    if not isinstance(machine, MachineModel):
        raise MachineError(f"compiled: expected a Machine, got {type(machine).__name__}")
    key = _content(machine)
    with _lock:
        state = _BY_CONTENT.get(key)
        if state is None:
            state = _BY_CONTENT[key] = Compiled(machine)
            while len(_BY_CONTENT) > CACHE_SIZE:
                _drop(_BY_CONTENT.popitem(last=False)[1])
        else:
            _BY_CONTENT.move_to_end(key)
        ident = id(machine)
        ref = weakref.ref(machine, lambda _ref, ident=ident: _unlink(ident, _ref))
        _BY_ID[ident] = (ref, state)
        _STATE[ident] = state
        state._ids.add(ident)
    return state


def _unlink(ident: int, ref) -> None:
    """Forget the identity entry of a machine object that is gone."""
    entry = _BY_ID.get(ident)
    if entry is not None and entry[0] is ref:
        del _BY_ID[ident]
        _STATE.pop(ident, None)
        entry[1]._ids.discard(ident)


def _drop(state: Compiled) -> None:
    """Forget the identity entries that lead to ``state`` (dropped from the cache)."""
    for ident in list(state._ids):
        _BY_ID.pop(ident, None)
        _STATE.pop(ident, None)
    state._ids.clear()


#: What else a module of the process keeps of compiled states (:func:`on_forget`).
_HOOKS: list = []


def on_forget(hook: Callable[[], None]) -> None:
    """Have :func:`forget` call ``hook()`` too: for what a module keeps per process
    beside the compiled states (what it said once, what it could not build)."""
    _HOOKS.append(hook)


def forget() -> None:
    """Drop every compiled state of this process (each is made again when used), and
    what the modules keep beside them (:func:`on_forget`)."""
    with _lock:
        _BY_CONTENT.clear()
        _BY_ID.clear()
        _STATE.clear()
    for hook in _HOOKS:
        hook()


def _after_fork() -> None:
    """In a forked child: a new lock (the parent's may have been held by a thread
    the child does not have) and an empty cache."""
    global _lock
    _lock = threading.Lock()
    _BY_CONTENT.clear()
    _BY_ID.clear()
    _STATE.clear()


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_after_fork)
