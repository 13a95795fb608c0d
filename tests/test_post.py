"""The five-axis post-processor (reconkin.machining.post), its G-code
(reconkin.machining.gcode) and the verifier (reconkin.machining.verify): block ends
checked with independent models of the two built-in five-axis machines written here
with plain rotations and translations; between blocks by the verifier; the pole
turned within the cone; rewinds only as the range forces; bad input refused."""

from __future__ import annotations

import math

import numpy as np
import pytest

import reconkin
from five_axis_models import head_head, table_table
from reconkin.errors import MachineError
from reconkin.machining.gcode import read_program, write_program
from reconkin.machining.post import axis_words, post
from reconkin.machining.verify import verify


MODELS = {"five-axis-head-head": (head_head, -100.0),
          "five-axis-table-table": (table_table, 150.0)}


def _through_the_pole(z0, n=300, miss=0.002):
    """A stroke whose tool axis tilts from −40° to 40° about y, passing ``miss`` (rad)
    beside the pole (the tool axis vertical)."""
    t = np.linspace(-1, 1, n)
    tilt = np.radians(40) * t
    P = np.stack([60 * t, 10 * np.ones(n), z0 + 5 * np.cos(t)], 1)
    A = np.stack([np.sin(tilt), miss * np.ones(n), np.cos(tilt)], 1)
    return P, A / np.linalg.norm(A, axis=1, keepdims=True)


@pytest.fixture(scope="module", params=sorted(MODELS))
def posted(request):
    name = request.param
    m = reconkin.load(name)
    model, z0 = MODELS[name]
    P, A = _through_the_pole(z0)
    return name, m, model, P, A, post(m, P, A, feed=np.full(len(P), 800.0))


def test_every_point_is_reached_exactly_by_an_independent_model(posted):
    name, m, model, P, A, r = posted
    assert r.summary["points_in"] == len(P)
    assert not [e for e in r.events if e.kind in ("not-reached", "over-tolerance")]
    held = np.zeros(len(r.q), dtype=bool)
    for e in r.events:
        if e.kind == "pole":
            held[e.first:e.last + 1] = True
    program = read_program(r.program(), r.names, r.rotary)      # what the machine reads
    for q, s, h in zip(program.q, r.source, held):
        if abs(s - round(s)) > 1e-12:
            continue                                             # an inserted point
        k = int(round(s))
        T = model(*q)
        assert np.linalg.norm(T[:3, 3] - P[k]) <= 1e-3         # 1 µm (the words: 5 decimals)
        angle = math.acos(min(1.0, float(-T[:3, 2] @ A[k])))          # z of the tool: down
        assert angle <= (math.radians(0.5) if h else 1e-6), (k, angle)


def test_between_blocks_within_the_tolerance(posted):
    name, m, model, P, A, r = posted
    program = read_program(r.program(), r.names, r.rotary)
    v = verify(m, program, P, A, tolerance=0.01, angle_tolerance=math.radians(0.5))
    assert v.ok, v.summary
    assert v.summary["max_distance_mm"] <= 0.01
    assert r.summary["inserted"] > 0                 # the pole's turn needed points


def test_the_free_axis_turns_only_near_the_pole(posted):
    """C turns only where the tool axis is within 2° of the C axis, once by about
    180° where A's range forces it (the table-table's A stops at −30°; the head-head's
    A may pass through 0); one pole stretch (within the 0.5° cone) is reported."""
    name, m, model, P, A, r = posted
    poles = [e for e in r.events if e.kind == "pole"]
    assert len(poles) == 1 and "C" in poles[0].axes
    c = r.names.index("C")
    step = np.abs(np.diff(r.q[:, c]))
    k = np.floor(r.source).astype(int)
    to_pole = np.degrees(np.arccos(np.clip(np.abs(A[k, 2]), -1, 1)))   # C is vertical
    fast = np.flatnonzero(step > math.radians(1)) + 1
    assert len(fast) and (np.minimum(to_pole[fast], to_pole[fast - 1]) <= 2).all()
    total = math.degrees(abs(r.q[-1, c] - r.q[0, c]))
    if name == "five-axis-table-table":
        assert 170 < total < 190
    else:
        assert total < 1


def test_a_spiral_rewinds_only_as_the_range_forces():
    """The table-table's C spans ±360° (two turns): a spiral of 9.75 turns of the tool
    about z needs five stretches of at most two turns, so four rewinds; no more."""
    m = reconkin.load("five-axis-table-table")
    n = 3900
    s = np.linspace(0, 9.75 * 2 * np.pi, n)
    P = np.stack([50 * np.cos(s), 50 * np.sin(s), np.full(n, 150.0)], 1)
    tilt = np.radians(20)
    A = np.stack([np.sin(tilt) * np.cos(s), np.sin(tilt) * np.sin(s),
                  np.full(n, np.cos(tilt))], 1)
    r = post(m, P, A, feed=np.full(n, 2000.0))
    assert r.summary["rewinds"] == math.ceil(9.75 / 2) - 1 == 4
    assert not [e for e in r.events if e.kind in ("not-reached", "branch-change")]


def test_gcode_round_trip_and_its_words():
    names, rot = ["X", "Y", "Z", "A", "C"], [False] * 3 + [True] * 2
    q = np.array([[1.5, -2.25, 30.0, 0.1, -3.0], [1.5, -2.0, 30.0, 0.2, -3.1],
                  [2.0, -2.0, 31.0, 0.2, -3.1]])
    text = write_program(names, rot, q, motion=["G0", "G1", "G1"], feed=[np.nan, 2.5, 500],
                         inverse=[False, True, False], dialect="linuxcnc", tolerance=0.01)
    assert text.splitlines()[1].startswith("G17 G40 G49 G21 G90 G94 G64 P0.01")
    assert "G93 G1" in text and "G94 G1" in text and text.rstrip().endswith("M2")
    p = read_program(text, names, rot)
    np.testing.assert_allclose(p.q, q, atol=1e-5)
    assert p.motion == ("G0", "G1", "G1") and p.inverse.tolist() == [False, True, False]
    assert p.feed[1:].tolist() == [2.5, 500.0]


@pytest.mark.parametrize("text, message", [
    ("G0 X1 Q5\n", "Q5: Q is not an axis of the machine"),
    ("G91 G1 X1 F100\n", "G91 (incremental) is not read"),
    ("G93 G1 X1\n", "G1 without a feed (F) in inverse time"),
    ("G1 X1\n", "G1 without a feed"),
    ("X1\n", "an axis moves before any G0 or G1"),
    ("G0 X1 (open\n", "unbalanced parentheses"),
    ("G2 X1 Y1 I1 F100\n", "G2 is not read"),
    ("G0 X1 #1\n", "not a G-code word: '#1'"),
])
def test_a_bad_program_is_one_line_naming_its_line(text, message):
    with pytest.raises(MachineError) as exc:
        read_program("G21 G90\n" + text, ["X", "Y", "Z", "A", "C"], [False] * 3 + [True] * 2,
                     source="p.ngc")
    line = str(exc.value)
    assert "\n" not in line and line.startswith("p.ngc:2: ") and message in line, line


def test_verify_finds_a_damaged_program(posted):
    name, m, model, P, A, r = posted
    program = read_program(r.program(), r.names, r.rotary)
    q = program.q.copy()
    q[len(q) // 3, r.names.index("Z")] += 0.05       # 50 µm across the stroke, one block
    bad = type(program)(q, program.motion, program.feed, program.inverse, program.line,
                        program.units)
    v = verify(m, bad, P, A)
    assert not v.ok and v.summary["blocks_over_tolerance"] >= 1
    assert v.end_distance[len(q) // 3] == pytest.approx(0.05, rel=0.2)


def test_the_axes_are_named_from_their_directions():
    assert axis_words(reconkin.load("five-axis-head-head")) == ("X", "Y", "Z", "C", "A")
    assert axis_words(reconkin.load("five-axis-table-table")) == ("C", "A", "X", "Y", "Z")


def test_post_refuses_what_it_cannot_do():
    P, A = _through_the_pole(150.0, 10)
    with pytest.raises(MachineError, match="post needs a five-axis machine"):
        post(reconkin.load("pa10-6c"), P, A)
    m = reconkin.load("five-axis-table-table")
    with pytest.raises(MachineError, match="tool axis 2 has length 0"):
        post(m, P[:3], np.array([[0, 0, 1.0], [0, 0, 0], [0, 0, 1]]))
    with pytest.raises(MachineError, match="tolerance must be a positive number"):
        post(m, P, A, tolerance=0)


def test_axis_velocity_and_acceleration_limits_hold():
    """With a maximum velocity and acceleration per axis, the blocks' times make
    every axis's speed and its change between feed blocks within them (computed here
    from the blocks), and the slowed blocks are reported."""
    m = reconkin.load("five-axis-table-table")
    P, A = _through_the_pole(150.0, 200)
    vmax = np.array([math.radians(3600), math.radians(3600), 5000, 5000, 5000])   # /min
    amax = np.array([math.radians(200), math.radians(200), 500, 500, 500])         # /s²
    r = post(m, P, A, feed=np.full(len(P), 3000.0), max_velocity=vmax, max_acceleration=amax)
    g1 = np.array([k == "G1" for k in r.motion])
    dq = np.diff(r.q, axis=0)
    t = r.time[1:]
    assert (t[g1[1:]] > 0).all()
    speed = np.abs(dq) / np.where(t > 0, t, np.inf)[:, None]              # per minute
    assert (speed <= vmax * (1 + 1e-9)).all()
    v = dq / np.where(t > 0, t * 60, np.inf)[:, None]                     # per second
    both = g1[2:] & g1[1:-1]
    acc = np.abs(v[1:] - v[:-1]) / ((t[1:] + t[:-1]) * 30)[:, None]
    assert (acc[both] <= amax * (1 + 1e-6)).all()
    limited = [e for e in r.events if e.kind == "feed-limited"]
    assert any("acceleration" in e.detail for e in limited)
    assert r.summary["feed_limited_blocks"] == len(limited)


def test_a_machine_without_rotary_axes_is_refused(tmp_path):
    """A three-axis mill given a tool-axis program: one line, nothing solved."""
    from reconkin.model import Joint
    mill = reconkin.Machine("XYZ mill", [Joint("T", theta=0, alpha=-90),
                                         Joint("T", theta=-90, alpha=-90),
                                         Joint("T", theta=0, alpha=0)])
    P, A = _through_the_pole(150.0, 5)
    with pytest.raises(MachineError) as exc:
        post(mill, P, A)
    assert "post needs a five-axis machine" in str(exc.value)
    assert "\n" not in str(exc.value)
