"""The paper's kinematics, each equation written once, over any scalar algebra.

Every function here uses only ``+``, ``-``, ``*`` on its scalars, plus the zero, one and
reduction hook of an :class:`~reconkin.algebra.Algebra`, so the same code computes with
Python floats (the scalar reference), NumPy arrays of shape ``(N,)`` (batches), SymPy
and SymEngine expressions (symbolic Jacobians, the unified CNC-R GKM) and polynomials
in the sines and cosines of the angles (singularity analysis).

Representations (all tuples, whatever the scalars):

* a **link** is ``(C, S, d, a, Ks, Kc)``: cos θ, sin θ, the offset d, the length a, and
  the twist's control values K_s = sin α, K_c = cos α (paper eq. 4, 5), with the joint
  variable already added to θ (R joint) or d (T joint);
* a **frame** is the top 3×4 block of a homogeneous transform, row-major, 12 scalars
  ``(r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz)``;
* a **column** of the geometric Jacobian is ``(vx, vy, vz, ωx, ωy, ωz)``: rows (v, ω);
* a joint's **weights** are ``(R_i, T_i)`` of the paper's eq. 3: the integers ``(1, 0)``
  for a rotational and ``(0, 1)`` for a translational joint of a concrete machine (the
  vanishing parts are then never computed), symbols for the unified model.

Standard DH throughout: ``A_i = Rz(θ)·Tz(d)·Tx(a)·Rx(α)``; the Jacobian is the
geometric Jacobian of the origin of the last frame (not a velocity twist).

Examples
--------
>>> from reconkin.algebra import FLOAT
>>> links = [(1.0, 0.0, 0.0, 1.0, 0.0, 1.0), (1.0, 0.0, 0.0, 1.0, 0.0, 1.0)]  # planar RR
>>> frames = chain(links, FLOAT)
>>> frames[-1][3], frames[-1][7]                     # tip at (2, 0)
(2.0, 0.0)
>>> [c[:2] for c in vector_columns(frames, [(1, 0), (1, 0)], FLOAT)]
[(0.0, 2.0), (0.0, 1.0)]
"""

from __future__ import annotations

from typing import Any, Sequence

from .algebra import Algebra

__all__ = ["link_transform", "chain", "vector_columns", "newton_euler_columns",
           "jacobian_columns", "METHOD_FRAME", "rotate_columns", "rotation_of", "position_of",
           "inverse", "compose", "chain_from", "cross", "Frame", "Column", "Link"]

Frame = tuple
"""12 scalars: the top 3×4 block of a homogeneous transform, row-major."""
Column = tuple
"""6 scalars: one column ``(vx, vy, vz, ωx, ωy, ωz)`` of a geometric Jacobian."""
Link = tuple
"""6 scalars ``(C, S, d, a, Ks, Kc)`` of one DH row, the joint variable included."""


def _scale3(w: Any, x: tuple, zero: Any) -> tuple:
    """``w·x`` for a 3-vector; an integer weight 1 or 0 is not multiplied."""
    if type(w) is int:
        if w == 1:
            return x
        if w == 0:
            return (zero, zero, zero)
    return (w * x[0], w * x[1], w * x[2])


def _weighted(w: Any, x: Any, zero: Any) -> Any:
    """``w·x``, with an integer weight 1 or 0 (a concrete joint type) not multiplied."""
    if type(w) is int:
        return x if w == 1 else (zero if w == 0 else w * x)
    return w * x


def link_transform(link: Link, alg: Algebra) -> Frame:
    """The link transform ``^{i-1}A_i`` of the paper's equation 1.

    ::

        [ C   -Kc·S    Ks·S   a·C ]
        [ S    Kc·C   -Ks·C   a·S ]      rotation: eq. 12 (transposed); position: eq. 13
        [ 0    Ks      Kc     d   ]

    Parameters
    ----------
    link : (C, S, d, a, Ks, Kc)
    alg : Algebra

    Returns
    -------
    Frame
        12 scalars, row-major 3×4.
    """
    C, S, d, a, Ks, Kc = link
    return (C, -Kc * S, Ks * S, a * C,
            S, Kc * C, -Ks * C, a * S,
            alg.zero, Ks, Kc, d)


def chain(links: Sequence[Link], alg: Algebra, start: Frame | None = None) -> list[Frame]:
    """The frames ``^0T_i = ^0T_{i-1} · ^{i-1}A_i``, i = 0..n (index 0 the identity).

    The products of the paper's equation 1; ``^0T_n`` is the forward kinematics.

    Parameters
    ----------
    links : sequence of Link
    alg : Algebra
        Its ``reduce`` hook is applied to every entry of every frame.
    start : Frame, optional
        The first frame (default the identity): the chain is then expressed in the
        coordinates that ``start`` is given in.

    Returns
    -------
    list of Frame, length n + 1
    """
    o, z, reduce = alg.one, alg.zero, alg.reduce
    T = start if start is not None else (o, z, z, z, z, o, z, z, z, z, o, z)
    frames = [T]
    for C, S, d, a, Ks, Kc in links:            # T · A, A of eq. 1 (third row 0, Ks, Kc)
        r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = T
        yx, yy, zx, zy, ax, ay = -Kc * S, Kc * C, Ks * S, -Ks * C, a * C, a * S
        T = (r00 * C + r01 * S, r00 * yx + r01 * yy + r02 * Ks,
             r00 * zx + r01 * zy + r02 * Kc, px + r00 * ax + r01 * ay + r02 * d,
             r10 * C + r11 * S, r10 * yx + r11 * yy + r12 * Ks,
             r10 * zx + r11 * zy + r12 * Kc, py + r10 * ax + r11 * ay + r12 * d,
             r20 * C + r21 * S, r20 * yx + r21 * yy + r22 * Ks,
             r20 * zx + r21 * zy + r22 * Kc, pz + r20 * ax + r21 * ay + r22 * d)
        if reduce is not None:
            T = tuple(map(reduce, T))
        frames.append(T)
    return frames


def chain_from(links: Sequence[Link], alg: Algebra, k: int) -> list[Frame]:
    """The frames ``^kT_i``, i = 0..n: the chain of eq. 1 seen from frame k.

    Forward from frame k (``^kT_i = ^kT_{i-1} · A_i`` for i > k, :func:`chain`) and
    backward (``^kT_{i-1} = ^kT_i · A_i⁻¹`` for i ≤ k): every frame in frame k's
    coordinates directly, not through the base frame. With ``k = 0`` it is
    :func:`chain`; the vector-method columns of these frames are the Jacobian in
    frame k (Khalil and Renaud's intermediate frame).
    """
    o, z = alg.one, alg.zero
    identity = (o, z, z, z, z, o, z, z, z, z, o, z)
    out = [identity] * (len(links) + 1)
    out[k:] = chain(links[k:], alg, identity)
    T = identity
    for i in range(k, 0, -1):
        T = compose(T, inverse(link_transform(links[i - 1], alg), alg))
        if alg.reduce is not None:
            T = tuple(map(alg.reduce, T))
        out[i - 1] = T
    return out


def cross(u: Sequence, v: Sequence) -> tuple:
    """The cross product ``u × v`` of two 3-vectors."""
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def vector_columns(frames: Sequence[Frame], weights: Sequence[tuple], alg: Algebra,
                   point: Sequence | None = None) -> list[Column]:
    """Columns of the base-frame geometric Jacobian by vector cross products.

    The paper's equations 14–17 (and 19 for the unified model): with ``z_{i-1}`` the
    third column of ``^0R_{i-1}`` (eq. 16) and ``p_j`` the origin of frame j (eq. 17),
    column i is ``R_i [z_{i-1} × (p_n − p_{i-1}); z_{i-1}] + T_i [z_{i-1}; 0]``.

    Parameters
    ----------
    frames : sequence of Frame
        ``frames[i]`` is ``^0T_i`` (:func:`chain` of the links): its z axis and origin
        serve column i + 1; the last one gives ``p_n`` unless ``point`` is given.
    weights : sequence of (R_i, T_i)
        One per column wanted (the first ``len(weights)`` frames are used).
    alg : Algebra
    point : 3 scalars, optional
        The point whose velocity the columns give (default ``p_n``, the origin of the
        last frame; the singularity analysis uses the wrist centre).

    Returns
    -------
    list of Column, length ``len(weights)``
        Rows ``(v, ω)`` in the frames' coordinates.
    """
    zero = alg.zero
    zeros = (zero, zero, zero)
    tx, ty, tz = point if point is not None else position_of(frames[-1])
    reduce = alg.reduce
    columns = []
    for Ti, (rw, tw) in zip(frames, weights):
        z = (Ti[2], Ti[6], Ti[10])                                     # z_{i-1}
        concrete = type(rw) is int and type(tw) is int
        if concrete and rw == 0 and tw == 1:                           # T joint: [z; 0]
            columns.append(z + zeros if reduce is None else tuple(map(reduce, z + zeros)))
            continue
        rx, ry, rz = tx - Ti[3], ty - Ti[7], tz - Ti[11]
        lin = (z[1] * rz - z[2] * ry, z[2] * rx - z[0] * rz, z[0] * ry - z[1] * rx)
        if concrete and rw == 1 and tw == 0:                           # R joint: [z × r; z]
            col = lin + z
        else:                                        # R_i [z × r; z] + T_i [z; 0]
            v, t = _scale3(rw, lin, zero), _scale3(tw, z, zero)
            col = (v[0] + t[0], v[1] + t[1], v[2] + t[2]) + _scale3(rw, z, zero)
        columns.append(col if reduce is None else tuple(map(reduce, col)))
    return columns


def newton_euler_columns(links: Sequence[Link], weights: Sequence[tuple], alg: Algebra
                         ) -> list[Column]:
    """Columns of the end-effector-frame geometric Jacobian by velocity propagation.

    The paper's equations 8–11 (and 18 for the unified model), with equation 11 read
    consistently (a translational joint adds no angular velocity): with ``R = ^{i-1}R_i``
    and ``P = ^{i-1}P_i`` of link i (eq. 12, 13) and ``z = (0, 0, 1)``::

        ω_i = Rᵀ (ω_{i−1} + R_i q̇_i z)
        v_i = Rᵀ (v_{i−1} + (ω_{i−1} + R_i q̇_i z) × P + T_i q̇_i z)

    Both are linear in q̇, so each column propagates directly: column j starts at link
    j as ``(v, ω) = (T_j z, R_j z)`` and is carried through links j..n.

    Parameters
    ----------
    links : sequence of Link, length n
    weights : sequence of (R_i, T_i), length n
    alg : Algebra

    Returns
    -------
    list of Column, length n
        Rows ``(v, ω)`` in the coordinates of the last frame.
    """
    zero, one, reduce = alg.zero, alg.one, alg.reduce
    columns: list[list] = []                 # per joint: [vx, vy, vz, ωx, ωy, ωz]
    for link, (rw, tw) in zip(links, weights):
        # the third row of the link's rotation is (0, Ks, Kc) (eq. 1): its zero is never
        # multiplied (a product with an exact zero costs a symbolic engine dearly)
        r00, r01, r02, Px, r10, r11, r12, Py, _, r21, r22, Pz = link_transform(link, alg)
        for c in columns:                    # the joints before this link, carried through
            vx, vy, vz, wx, wy, wz = c
            vx, vy, vz = vx + wy * Pz - wz * Py, vy + wz * Px - wx * Pz, vz + wx * Py - wy * Px
            c[:] = (r00 * vx + r10 * vy, r01 * vx + r11 * vy + r21 * vz,       # Rᵀ v
                    r02 * vx + r12 * vy + r22 * vz,
                    r00 * wx + r10 * wy, r01 * wx + r11 * wy + r21 * wz,       # Rᵀ ω
                    r02 * wx + r12 * wy + r22 * wz)
        # this link's own joint: ω = (0, 0, R_i) and v = (0, 0, T_i) before the link, so
        # v + ω × P = (−R_i P_y, R_i P_x, T_i) and Rᵀ ω = R_i (0, Ks, Kc)
        vx, vy, vz = -_weighted(rw, Py, zero), _weighted(rw, Px, zero), _weighted(tw, one, zero)
        columns.append([r00 * vx + r10 * vy, r01 * vx + r11 * vy + r21 * vz,
                        r02 * vx + r12 * vy + r22 * vz,
                        zero, _weighted(rw, r21, zero), _weighted(rw, r22, zero)])
        if reduce is not None:
            for c in columns:
                c[:] = map(reduce, c)
    return [tuple(c) for c in columns]


def inverse(frame: Frame, alg: Algebra) -> Frame:
    """The inverse of a rigid frame: ``(Rᵀ, −Rᵀ p)``."""
    r00, r01, r02, px, r10, r11, r12, py, r20, r21, r22, pz = frame
    out = (r00, r10, r20, -(r00 * px + r10 * py + r20 * pz),
           r01, r11, r21, -(r01 * px + r11 * py + r21 * pz),
           r02, r12, r22, -(r02 * px + r12 * py + r22 * pz))
    return out if alg.reduce is None else tuple(alg.reduce(x) for x in out)


def compose(a: Frame, b: Frame) -> Frame:
    """The product ``a · b`` of two frames (e.g. ``^0T_n`` and the tool in frame n)."""
    a00, a01, a02, ax, a10, a11, a12, ay, a20, a21, a22, az = a
    b00, b01, b02, bx, b10, b11, b12, by, b20, b21, b22, bz = b
    return (a00 * b00 + a01 * b10 + a02 * b20, a00 * b01 + a01 * b11 + a02 * b21,
            a00 * b02 + a01 * b12 + a02 * b22, ax + a00 * bx + a01 * by + a02 * bz,
            a10 * b00 + a11 * b10 + a12 * b20, a10 * b01 + a11 * b11 + a12 * b21,
            a10 * b02 + a11 * b12 + a12 * b22, ay + a10 * bx + a11 * by + a12 * bz,
            a20 * b00 + a21 * b10 + a22 * b20, a20 * b01 + a21 * b11 + a22 * b21,
            a20 * b02 + a21 * b12 + a22 * b22, az + a20 * bx + a21 * by + a22 * bz)


def rotation_of(frame: Frame) -> tuple:
    """The rotation of a frame, 9 scalars row-major."""
    return frame[0:3] + frame[4:7] + frame[8:11]


def position_of(frame: Frame) -> tuple:
    """The origin of a frame, 3 scalars."""
    return frame[3], frame[7], frame[11]


def rotate_columns(columns: Sequence[Column], rotation: Sequence, transpose: bool = False,
                   alg: Algebra | None = None) -> list[Column]:
    """Change the coordinates of Jacobian columns: ``diag(R, R) · J`` (paper eq. 21).

    ``J_base = diag(⁰R_n, ⁰R_n) · J_ee``: the same rotation applied to the linear and
    the angular rows; the reference point (the origin of the last frame) is unchanged.

    Parameters
    ----------
    columns : sequence of Column
    rotation : 9 scalars
        ``⁰R_n`` row-major (:func:`rotation_of` of the last frame).
    transpose : bool, default False
        Apply ``diag(Rᵀ, Rᵀ)`` instead: base to end-effector coordinates.
    alg : Algebra, optional
        Its ``reduce`` hook, if any, is applied to every entry.
    """
    r = rotation
    if transpose:
        r = (r[0], r[3], r[6], r[1], r[4], r[7], r[2], r[5], r[8])

    def rot(x: Sequence) -> tuple:
        return (r[0] * x[0] + r[1] * x[1] + r[2] * x[2],
                r[3] * x[0] + r[4] * x[1] + r[5] * x[2],
                r[6] * x[0] + r[7] * x[1] + r[8] * x[2])
    reduce = alg.reduce if alg is not None else None
    out = []
    for c in columns:
        col = rot(c[:3]) + rot(c[3:])
        out.append(col if reduce is None else tuple(reduce(x) for x in col))
    return out


METHOD_FRAME = {"vector": "base", "newton-euler": "end-effector"}
"""The frame each method computes in: vector cross products in the base frame (eq. 14–17),
velocity propagation in the end-effector frame (eq. 8–11)."""


def jacobian_columns(links: Sequence[Link], weights: Sequence[tuple], alg: Algebra,
                     method: str = "vector", frame: str | None = None
                     ) -> tuple[list[Column], list[Frame] | None]:
    """The geometric Jacobian's columns by either of the paper's methods, in either frame.

    Parameters
    ----------
    links : sequence of Link, length n
    weights : sequence of (R_i, T_i), length n
    alg : Algebra
    method : {"vector", "newton-euler"}
        Eq. 14–17 (base frame) or eq. 8–11 (end-effector frame). Not checked here: the
        callers check their arguments.
    frame : {"base", "end-effector"} or int, optional
        Default the method's own frame (:data:`METHOD_FRAME`); the other one is reached by
        eq. 21 (:func:`rotate_columns`). An integer k (0..n) gives the columns in frame
        k: the vector method on the frames of :func:`chain_from` (computed in frame k
        directly), Newton–Euler rotated from frame n by ``^kR_n``.

    Returns
    -------
    columns : list of Column, length n
        Rows ``(v, ω)`` of the origin of the last frame.
    frames : list of Frame or None
        The chain ``^0T_0..^0T_n`` when it was computed (vector method or a change of
        frame), else None.
    """
    frame = METHOD_FRAME[method] if frame is None else frame
    if type(frame) is int:                       # an intermediate frame k (Khalil–Renaud)
        frames = chain_from(links, alg, frame)
        if method == "vector":
            return vector_columns(frames, weights, alg), frames
        columns = newton_euler_columns(links, weights, alg)        # in frame n
        return rotate_columns(columns, rotation_of(frames[-1]), alg=alg), frames
    frames = chain(links, alg) if (method == "vector" or frame != METHOD_FRAME[method]) else None
    if method == "vector":
        columns = vector_columns(frames, weights, alg)
    else:
        columns = newton_euler_columns(links, weights, alg)
    if frame != METHOD_FRAME[method]:
        columns = rotate_columns(columns, rotation_of(frames[-1]),
                                 transpose=(frame == "end-effector"), alg=alg)
    return columns, frames
