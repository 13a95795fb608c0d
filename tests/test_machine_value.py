"""A machine is a value (frozen, ==, hash, pickle, deepcopy before and after any call);
what the methods make from it is its compiled state (reconkin.compiled), shared by
equal machines, made once under threads, renewed after fork."""

from __future__ import annotations

import copy
import dataclasses
import inspect
import multiprocessing
import pickle
import threading
import time

import numpy as np
import pytest

import reconkin
from reconkin import Machine, api, compiled_state
from reconkin.machine import METHOD_NAMES
from reconkin.model import MachineModel

FIELDS = {f.name for f in dataclasses.fields(MachineModel)}


def _used(m: Machine) -> Machine:
    """``m`` after the calls that make most of its compiled state."""
    q = np.full(m.n, 0.1)
    m.fkine(q)
    m.jacobian(q)
    m.jacobian_batch(np.tile(q, (3, 1)))
    m.manipulability(q)
    m.ikine(m.fkine(q), seeds=256)
    return m


@pytest.mark.parametrize("name", ["pa10-6c", "five-axis-head-head", "puma560"])
def test_pickle_and_deepcopy_after_every_call(name):
    m = _used(reconkin.load(name))
    for other in (pickle.loads(pickle.dumps(m)), copy.deepcopy(m), copy.copy(m)):
        assert other == m and hash(other) == hash(m)
        assert type(other) is Machine
        q = np.full(m.n, 0.2)
        assert np.array_equal(other.fkine(q), m.fkine(q))
    assert set(vars(m)) == FIELDS, "the machine keeps nothing but its fields"


def test_the_target_line():
    m = reconkin.load("pa10-6c")
    m.ikine(m.fkine([0.1] * 6))
    assert pickle.loads(pickle.dumps(m)) == m
    assert copy.deepcopy(m) == m


def test_frozen_and_compared_by_value():
    m = reconkin.load("pa10-6c")
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.name = "other"
    with pytest.raises(dataclasses.FrozenInstanceError):
        m.cache = {}
    other = dataclasses.replace(m, name="other")
    assert other != m and {m, reconkin.load("pa10-6c"), other} == {m, other}


def test_methods_are_in_the_class():
    for name in METHOD_NAMES:
        method = Machine.__dict__[name]
        assert inspect.isfunction(method) and method.__doc__
        assert getattr(api, name) is method
    params = inspect.signature(Machine.jacobian).parameters
    assert list(params)[:3] == ["self", "q", "method"]
    assert "jacobian" in Machine.__dict__ and "jacobian" not in MachineModel.__dict__


def test_equal_machines_share_a_state_a_changed_one_gets_its_own():
    m = reconkin.load("pa10-6c")
    state = reconkin.compiled(m)
    assert reconkin.compiled(reconkin.load("pa10-6c")) is state
    assert reconkin.compiled(copy.deepcopy(m)) is state
    moved = dataclasses.replace(m, joints=(dataclasses.replace(m.joints[0], d=300),)
                                + m.joints[1:])
    assert reconkin.compiled(moved) is not state
    q = np.full(6, 0.3)
    assert not np.allclose(moved.fkine(q), m.fkine(q))  # nothing of m's state used


def test_not_a_machine():
    with pytest.raises(reconkin.MachineError, match="expected a Machine, got dict"):
        reconkin.compiled({})
    with pytest.raises(reconkin.MachineError, match="unknown compiled part 'nope'"):
        reconkin.compiled(reconkin.load("pa10-6c")).part("nope", dict)


def test_the_cache_keeps_the_last_machines(monkeypatch):
    monkeypatch.setattr(compiled_state, "CACHE_SIZE", 3)
    base = reconkin.load("pa10-6c")
    machines = [dataclasses.replace(base, name=f"m{i}") for i in range(5)]
    states = [reconkin.compiled(m) for m in machines]
    assert reconkin.compiled(machines[4]) is states[4]      # among the last three
    assert reconkin.compiled(machines[0]) is not states[0]  # dropped, made again
    assert np.allclose(machines[0].jacobian([0.1] * 6), base.jacobian([0.1] * 6))


def test_a_part_is_made_once_under_threads():
    m = dataclasses.replace(reconkin.load("pa10-6c"), name="threads")
    state = reconkin.compiled(m)
    made, barrier = [], threading.Barrier(8)

    def build():
        made.append(1)
        time.sleep(0.05)
        return object()

    got = [None] * 8

    def work(i):
        barrier.wait()
        got[i] = reconkin.compiled(m).part("reach", build)

    threads = [threading.Thread(target=work, args=(i,)) for i in range(8)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert len(made) == 1 and all(g is got[0] for g in got)
    assert state.part("reach", build) is got[0] and len(made) == 1


def _child_parts(m, queue):
    queue.put((reconkin.compiled(m).made(), m.ikine(m.fkine([0.2] * 6), seeds=256).success))


@pytest.mark.skipif("fork" not in multiprocessing.get_all_start_methods(),
                    reason="no fork on this system")
def test_a_forked_child_starts_with_no_compiled_state():
    m = _used(reconkin.load("pa10-6c"))
    assert "ik" in reconkin.compiled(m).made()
    ctx = multiprocessing.get_context("fork")
    queue = ctx.Queue()
    child = ctx.Process(target=_child_parts, args=(m, queue))
    child.start()
    made, success = queue.get(timeout=60)
    child.join(60)
    assert child.exitcode == 0
    assert made == () and success


def _fkine_in_worker(m):
    return m.fkine([0.3] * m.n)


def test_a_used_machine_goes_to_a_spawned_worker():
    m = _used(reconkin.load("five-axis-head-head"))
    with multiprocessing.get_context("spawn").Pool(1) as pool:
        T = pool.apply(_fkine_in_worker, (m,))
    assert np.allclose(T, m.fkine([0.3] * m.n), atol=1e-12)
