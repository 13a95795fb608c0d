"""Peer-library half of the reconkin Jacobian benchmark.

The peer models are built by reconkin's own interchange (``reconkin.interop``:
``to_pinocchio``, ``to_rtb``); the reference below does not use reconkin, so the
self-check still tests them independently.  From a standard Denavit-Hartenberg
table it builds equivalent models in two peer libraries

* Pinocchio (PyPI ``pin``, import ``pinocchio``): ``computeFrameJacobian`` of
  an end-effector operational frame in ``LOCAL_WORLD_ALIGNED``;
* Robotics Toolbox for Python (PyPI ``roboticstoolbox-python``): a
  ``DHRobot`` made of ``RevoluteDH``/``PrismaticDH`` links, its ``jacob0``,
  and the ``ETS`` from ``robot.ets()`` with its (C-accelerated) ``jacob0``;

plus a small independent numpy reference Jacobian, availability probing and
a timing helper.

DH convention (standard, distal): ``A_i = Rz(theta) Tz(d) Tx(a) Rx(alpha)``;
for an ``"R"`` joint ``theta = q + theta_table``, for a ``"T"`` joint
``d = q + d_table``.  A table is a sequence of ``(type, theta, d, a, alpha)``
with angles in radians and lengths in the table's unit (e.g. mm); every
Jacobian here is in that same unit (no conversion), geometric, expressed in
the base frame, rows ``(v, omega)``.

Run ``python bench/_peers.py`` for the self-check and per-call timings.
"""

from __future__ import annotations

import importlib
import math
import timeit
from statistics import median
from typing import Callable, Sequence, Tuple

import numpy as np

DHRow = Tuple[str, float, float, float, float]  # (type, theta, d, a, alpha)

__all__ = [
    "DHRow",
    "PA10_6C_DEG",
    "CNC_DEG",
    "table_from_degrees",
    "available",
    "time_per_call",
    "dh_transform",
    "reference_fk",
    "reference_jacobian",
    "finite_difference_jacobian",
    "build_pinocchio",
    "pinocchio_jacobian_fn",
    "build_rtb",
    "rtb_dh_jacobian_fn",
    "rtb_ets_jacobian_fn",
    "pinocchio_fk_fn",
    "rtb_dh_fk_fn",
    "rtb_ets_fk_fn",
    "build_all",
    "build_all_fk",
]

# ---------------------------------------------------------------------------
# Benchmark tables: (type, theta_deg, d_mm, a_mm, alpha_deg)
# ---------------------------------------------------------------------------
PA10_6C_DEG: list = [
    ("R", 0.0, 317.0, 0.0, -90.0),
    ("R", -90.0, 0.0, 450.0, 0.0),
    ("R", 90.0, 0.0, 0.0, 90.0),
    ("R", 0.0, 480.0, 0.0, -90.0),
    ("R", 0.0, 0.0, 0.0, 90.0),
    ("R", 0.0, 70.0, 0.0, 0.0),
]

CNC_DEG: list = [
    ("T", 90.0, 4715.22, 0.0, 90.0),
    ("T", 90.0, 2714.59, 0.0, 90.0),
    ("T", 0.0, 0.0, 0.0, 0.0),
    ("R", 180.0, -2664.68, 0.0, -90.0),
    ("R", 0.0, 0.0, 0.0, 90.0),
    ("R", 0.0, -281.25, 0.0, 0.0),
]


def table_from_degrees(rows: Sequence[Tuple[str, float, float, float, float]]) -> list:
    """Convert ``(type, theta_deg, d, a, alpha_deg)`` rows to radians."""
    return [
        (str(t).upper(), math.radians(th), float(d), float(a), math.radians(al))
        for (t, th, d, a, al) in rows
    ]


def _check_table(table: Sequence[DHRow]) -> list:
    out = []
    for i, row in enumerate(table):
        if len(row) != 5:
            raise ValueError(f"DH row {i} must be (type, theta, d, a, alpha), got {row!r}")
        t = str(row[0]).upper()
        if t not in ("R", "T"):
            raise ValueError(f"DH row {i}: joint type must be 'R' or 'T', got {row[0]!r}")
        out.append((t, float(row[1]), float(row[2]), float(row[3]), float(row[4])))
    if not out:
        raise ValueError("empty DH table")
    return out


# ---------------------------------------------------------------------------
# Availability
# ---------------------------------------------------------------------------
_PEERS = {
    # peer name -> (import name, pip distribution)
    "pinocchio": ("pinocchio", "pin"),
    "rtb": ("roboticstoolbox", "roboticstoolbox-python"),
}


def available() -> dict:
    """Return ``{peer: (ok, reason)}`` for ``"pinocchio"`` and ``"rtb"``.

    ``reason`` is the version string when ``ok`` and the import error
    (type and message, plus the pip distribution to install) otherwise.  No
    fallback is ever substituted for a missing peer.
    """
    out = {}
    for name, (mod, dist) in _PEERS.items():
        try:
            m = importlib.import_module(mod)
        except Exception as exc:  # ImportError, but also ABI errors from wheels
            out[name] = (
                False,
                f"cannot import {mod!r} ({type(exc).__name__}: {exc}); "
                f"install with: pip install {dist}",
            )
            continue
        ver = getattr(m, "__version__", "unknown version")
        out[name] = (True, f"{mod} {ver} (pip: {dist})")
    return out


def _require(name: str):
    ok, reason = available()[name]
    if not ok:
        raise ImportError(f"peer {name!r} unavailable: {reason}")


# ---------------------------------------------------------------------------
# Timing
# ---------------------------------------------------------------------------
def time_per_call(
    fn: Callable[[np.ndarray], object],
    q,
    repeat: int = 7,
    number: int = 0,
    min_time: float = 0.2,
) -> float:
    """Median seconds per call of ``fn(q)`` measured with :mod:`timeit`.

    ``repeat`` timeit repeats of ``number`` calls each; the median over the
    repeats of (repeat time / number) is returned.  ``number=0`` picks it
    automatically (``timeit.Timer.autorange`` scaled so one repeat lasts
    about ``min_time`` seconds).  One untimed warm-up call is made first.
    """
    q = np.asarray(q, dtype=float)
    fn(q)  # warm-up (lazy init, caches)
    timer = timeit.Timer(lambda: fn(q))
    if number <= 0:
        n, t = timer.autorange()  # total >= 0.2 s
        number = max(1, int(n * min_time / max(t, 1e-12)))
    times = timer.repeat(repeat=repeat, number=number)
    return median(times) / number


# ---------------------------------------------------------------------------
# Independent numpy reference
# ---------------------------------------------------------------------------
def dh_transform(theta: float, d: float, a: float, alpha: float) -> np.ndarray:
    """Standard DH ``Rz(theta) Tz(d) Tx(a) Rx(alpha)`` as a 4x4 array."""
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def reference_fk(table: Sequence[DHRow], q) -> list:
    """Frames ``[T_0^0 = I, T_0^1, ..., T_0^n]`` (4x4 arrays) at ``q``."""
    table = _check_table(table)
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.size != len(table):
        raise ValueError(f"q has {q.size} entries, table has {len(table)} joints")
    T = np.eye(4)
    frames = [T]
    for (t, th, d, a, al), qi in zip(table, q):
        if t == "R":
            A = dh_transform(th + qi, d, a, al)
        else:
            A = dh_transform(th, d + qi, a, al)
        T = T @ A
        frames.append(T)
    return frames


def reference_jacobian(table: Sequence[DHRow], q) -> np.ndarray:
    """Geometric Jacobian, base frame, rows (v, omega), of the EE origin.

    Column i (joint i, acting about/along ``z_{i-1}`` at ``p_{i-1}``):
    R -> ``[z x (p_n - p_{i-1}); z]``, T -> ``[z; 0]``.
    """
    table = _check_table(table)
    frames = reference_fk(table, q)
    p_n = frames[-1][:3, 3]
    J = np.zeros((6, len(table)))
    for i, (t, *_rest) in enumerate(table):
        z = frames[i][:3, 2]
        p = frames[i][:3, 3]
        if t == "R":
            J[:3, i] = np.cross(z, p_n - p)
            J[3:, i] = z
        else:
            J[:3, i] = z
    return J


def finite_difference_jacobian(table: Sequence[DHRow], q, h: float = 1e-6) -> np.ndarray:
    """Central-difference Jacobian of :func:`reference_fk` (sanity check only).

    Rows (v, omega): v from the EE origin, omega = vee(dR/dq R^T).  Accuracy
    is ~h^2, so compare with a loose tolerance (~1e-6 relative).
    """
    table = _check_table(table)
    q = np.asarray(q, dtype=float).reshape(-1)
    J = np.zeros((6, len(table)))
    for i in range(len(table)):
        dq = np.zeros_like(q)
        dq[i] = h
        Tp = reference_fk(table, q + dq)[-1]
        Tm = reference_fk(table, q - dq)[-1]
        T0 = reference_fk(table, q)[-1]
        J[:3, i] = (Tp[:3, 3] - Tm[:3, 3]) / (2 * h)
        W = (Tp[:3, :3] - Tm[:3, :3]) / (2 * h) @ T0[:3, :3].T
        J[3:, i] = 0.5 * np.array([W[2, 1] - W[1, 2], W[0, 2] - W[2, 0], W[1, 0] - W[0, 1]])
    return J


# ---------------------------------------------------------------------------
# Pinocchio
# ---------------------------------------------------------------------------
def _machine(table: Sequence[DHRow], name: str = "dh_chain"):
    """``table`` as a reconkin Machine (radians, the table's length unit), for the
    peer builders of :mod:`reconkin.interop`."""
    from reconkin import Joint, Machine

    return Machine(name, tuple(Joint(t, theta=th, d=d, a=a, alpha=al, angle_unit="rad")
                               for t, th, d, a, al in _check_table(table)),
                   angle_unit="rad")


def build_pinocchio(table: Sequence[DHRow], ee_name: str = "ee"):
    """Build a Pinocchio model of ``table`` with ``reconkin.interop.pinocchio``.

    Returns ``(model, data, ee_frame_id)``.  R joints are ``JointModelRZ``,
    T joints ``JointModelPZ`` (the DH joint axis is the local z axis); joint i
    sits at the fixed part of row i-1 in joint i-1's frame, the EE frame at
    that of row n.  No inertias are attached (kinematics only).
    """
    _require("pinocchio")
    from reconkin.interop.pinocchio import to_pinocchio

    model, fid = to_pinocchio(_machine(table), tool_name=ee_name)
    return model, model.createData(), fid


def pinocchio_jacobian_fn(table: Sequence[DHRow]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(q) -> 6xn`` = ``pin.computeFrameJacobian(..., LOCAL_WORLD_ALIGNED)``.

    Pinocchio's layout is already rows (v, omega); LOCAL_WORLD_ALIGNED gives
    the velocity of the EE frame origin with base(world)-aligned axes, i.e.
    the geometric base-frame Jacobian.  computeFrameJacobian runs the
    forward kinematics itself, so each call is a full evaluation at ``q``.
    ``q`` must be a float64 numpy array of length ``model.nq``.
    """
    import pinocchio as pin

    model, data, fid = build_pinocchio(table)
    rf = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
    compute = pin.computeFrameJacobian

    def fn(q):
        return compute(model, data, q, fid, rf)

    return fn


def pinocchio_fk_fn(table: Sequence[DHRow]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(q) -> 4x4`` base->EE pose via ``framesForwardKinematics`` (check only)."""
    import pinocchio as pin

    model, data, fid = build_pinocchio(table)

    def fn(q):
        pin.framesForwardKinematics(model, data, q)
        return data.oMf[fid].homogeneous.copy()

    return fn


# ---------------------------------------------------------------------------
# Robotics Toolbox for Python
# ---------------------------------------------------------------------------
def build_rtb(table: Sequence[DHRow], name: str = "dh_chain"):
    """Build ``(DHRobot, ETS)`` for ``table`` with ``reconkin.interop.rtb``.

    Offset conventions: ``RevoluteDH(d, a, alpha, offset=theta_table)`` so
    ``theta = q + offset``; ``PrismaticDH(theta, a, alpha, offset=d_table)``
    so ``d = q + offset``.  The ETS is ``robot.ets()``.
    """
    _require("rtb")
    from reconkin.interop.rtb import to_rtb

    robot = to_rtb(_machine(table, name))
    return robot, robot.ets()


def rtb_dh_jacobian_fn(table: Sequence[DHRow]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(q) -> 6xn`` = ``DHRobot.jacob0(q)`` (pure-Python DH path)."""
    robot, _ets = build_rtb(table)
    jac = robot.jacob0

    def fn(q):
        return jac(q)

    return fn


def rtb_ets_jacobian_fn(table: Sequence[DHRow]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(q) -> 6xn`` = ``robot.ets().jacob0(q)`` (C-accelerated ETS path)."""
    _robot, ets = build_rtb(table)
    jac = ets.jacob0

    def fn(q):
        return jac(q)

    return fn


def rtb_dh_fk_fn(table: Sequence[DHRow]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(q) -> 4x4`` = ``DHRobot.fkine(q).A`` (check only)."""
    robot, _ets = build_rtb(table)
    return lambda q: np.asarray(robot.fkine(q).A)


def rtb_ets_fk_fn(table: Sequence[DHRow]) -> Callable[[np.ndarray], np.ndarray]:
    """``fn(q) -> 4x4`` = ``ETS.eval(q)`` (check only)."""
    _robot, ets = build_rtb(table)
    return lambda q: np.asarray(ets.eval(q))


def build_all_fk(table: Sequence[DHRow]) -> dict:
    """Like :func:`build_all` but for the EE pose; same keys."""
    avail = available()
    builders = [
        ("pinocchio.computeFrameJacobian", "pinocchio", pinocchio_fk_fn),
        ("rtb.DHRobot.jacob0", "rtb", rtb_dh_fk_fn),
        ("rtb.ETS.jacob0", "rtb", rtb_ets_fk_fn),
    ]
    out = {}
    for key, peer, builder in builders:
        ok, reason = avail[peer]
        out[key] = (builder(table), reason) if ok else (None, reason)
    return out


def build_all(table: Sequence[DHRow]) -> dict:
    """``{peer_fn_name: (fn or None, reason)}`` for every peer Jacobian.

    Names: ``"pinocchio.computeFrameJacobian"``, ``"rtb.DHRobot.jacob0"``,
    ``"rtb.ETS.jacob0"``.  A missing peer maps to ``(None, reason)``.
    """
    avail = available()
    out = {}
    builders = [
        ("pinocchio.computeFrameJacobian", "pinocchio", pinocchio_jacobian_fn),
        ("rtb.DHRobot.jacob0", "rtb", rtb_dh_jacobian_fn),
        ("rtb.ETS.jacob0", "rtb", rtb_ets_jacobian_fn),
    ]
    for key, peer, builder in builders:
        ok, reason = avail[peer]
        out[key] = (builder(table), reason) if ok else (None, reason)
    return out


# ---------------------------------------------------------------------------
# Self-check
# ---------------------------------------------------------------------------
def _self_check(n_q: int = 5, seed: int = 12345, tol: float = 1e-9) -> int:
    rng = np.random.default_rng(seed)
    print("peers:")
    for name, (ok, reason) in available().items():
        print(f"  {name:10s} {'OK ' if ok else 'N/A'} {reason}")
    print(f"numpy {np.__version__}")

    tables = {"PA10-6C": PA10_6C_DEG, "CNC": CNC_DEG}
    failures = 0
    timings = {}
    for tname, rows in tables.items():
        table = table_from_degrees(rows)
        peers = build_all(table)
        peers_fk = build_all_fk(table)
        qs = []
        for _ in range(n_q):
            q = np.empty(len(table))
            for i, (t, *_r) in enumerate(table):
                # R: radians in [-pi, pi]; T: +-500 table units (mm)
                q[i] = rng.uniform(-math.pi, math.pi) if t == "R" else rng.uniform(-500, 500)
            qs.append(q)
        # the reference itself against finite differences of its own FK
        fd_worst = 0.0
        for q in qs:
            Jr = reference_jacobian(table, q)
            scale = max(1.0, float(np.max(np.abs(Jr))))
            fd_worst = max(
                fd_worst,
                float(np.max(np.abs(finite_difference_jacobian(table, q) - Jr))) / scale,
            )
        if fd_worst >= 1e-6:
            failures += 1
        print(
            f"[{tname}] numpy reference vs central differences: {fd_worst:.2e}  "
            f"{'ok' if fd_worst < 1e-6 else 'FAIL'}"
        )
        for key, (fn, reason) in peers.items():
            if fn is None:
                print(f"[{tname}] {key}: SKIPPED ({reason})")
                continue
            worst = 0.0
            fk_worst = 0.0
            fk = peers_fk[key][0]
            for q in qs:
                # pose first: e.g. a dropped prismatic d offset leaves the CNC
                # Jacobian unchanged (it only translates every later frame)
                Tr = reference_fk(table, q)[-1]
                Tp = np.asarray(fk(q), dtype=float)
                fk_scale = max(1.0, float(np.max(np.abs(Tr))))
                fk_worst = max(fk_worst, float(np.max(np.abs(Tp - Tr))) / fk_scale)
                Jr = reference_jacobian(table, q)
                Jp = np.asarray(fn(q), dtype=float)
                assert Jp.shape == Jr.shape, (tname, key, Jp.shape, Jr.shape)
                scale = max(1.0, float(np.max(np.abs(Jr))))
                err = float(np.max(np.abs(Jp - Jr))) / scale
                worst = max(worst, err)
            status = "ok" if max(worst, fk_worst) < tol else "FAIL"
            if max(worst, fk_worst) >= tol:
                failures += 1
            print(
                f"[{tname}] {key}: max |J_peer - J_ref| / scale = {worst:.2e}, "
                f"EE pose {fk_worst:.2e}  {status}"
            )
        # timings (at the first random q), plus the numpy reference for scale
        q0 = qs[0]
        row = {}
        for key, (fn, _reason) in peers.items():
            if fn is not None:
                row[key] = time_per_call(fn, q0)
        row["numpy reference (this file)"] = time_per_call(
            lambda q, _t=table: reference_jacobian(_t, q), q0
        )
        timings[tname] = row

    print("\nper-call time (median of 7 timeit repeats):")
    for tname, row in timings.items():
        for key, t in row.items():
            print(f"  [{tname:7s}] {key:32s} {t * 1e6:10.2f} us")
    assert failures == 0, f"{failures} peer Jacobian(s) disagree with the reference"
    print("\nself-check passed")
    return 0


if __name__ == "__main__":
    raise SystemExit(_self_check())
