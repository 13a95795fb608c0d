"""Hypothesis strategies for random machines and joint vectors, shared by the tests."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from reconkin import Joint, Machine

lengths = st.floats(-500, 500, allow_nan=False, allow_infinity=False).map(lambda x: round(x, 3))
angles_deg = st.floats(-180, 180, allow_nan=False, allow_infinity=False).map(lambda x: round(x, 2))
right_angles = st.sampled_from([0, 90, -90, 180])


@st.composite
def joints(draw, twist=angles_deg) -> Joint:
    """A joint of either type with any table values (degrees)."""
    return Joint(draw(st.sampled_from("RT")), theta=draw(angles_deg), d=draw(lengths),
                 a=draw(lengths), alpha=draw(twist), angle_unit="deg")


@st.composite
def machines(draw, min_joints=1, max_joints=7, twist=angles_deg) -> Machine:
    """A random machine mixing R and T joints with arbitrary twists."""
    n = draw(st.integers(min_joints, max_joints))
    js = tuple(draw(joints(twist)) for _ in range(n))
    return Machine(name="random", joints=js, source="hypothesis", length_unit="mm",
                   angle_unit="deg")


@st.composite
def machine_and_q(draw, **kwargs) -> tuple[Machine, np.ndarray]:
    """A random machine and a joint vector for it (rad for R, mm for T)."""
    m = draw(machines(**kwargs))
    q = [draw(st.floats(-np.pi, np.pi) if j.is_rotational else st.floats(-300, 300))
         for j in m.joints]
    return m, np.array(q)
