"""The subproblems of the closed-form inverse kinematics, vectorised over targets.

Each function solves one small problem for N targets at once (NumPy arrays whose
leading axes are the targets and their candidates) and says which solutions are
real:

* :func:`cos_sin` — ``A cos θ + B sin θ = C``: 0, 1 (tangent) or 2 solutions, θ free
  when A = B = 0 (the one equation behind Paden–Kahan subproblems 2 and 3);
* :func:`two_rotations` — Paden–Kahan subproblem 2 in DH form: θa, θb with
  ``P1ᵀ Rz(−θa) v = Rz(θb) u`` (two rotations about axes that meet, bringing ``u``
  onto ``v``);
* :func:`trig_roots` — every real root of a trigonometric polynomial of degree ≤ D
  in one angle, given as a function: its coefficients from 2D + 2 samples by the
  discrete Fourier transform (exact for that degree), the roots those of a
  polynomial of degree 2D in z = e^{iθ} (the eigenvalues of its companion matrix)
  on the unit circle, each then polished by Newton's method;
* :func:`poly_roots` — the same for a polynomial of degree ≤ D in one length (a
  translational joint), from D + 1 Chebyshev samples.

Examples
--------
>>> import numpy as np
>>> th, ok, free = cos_sin(np.array([1.0]), np.array([0.0]), np.array([0.5]))
>>> np.degrees(th[0]).round(6).tolist(), ok[0].tolist(), bool(free[0])
([60.0, -60.0], [True, True], False)
>>> q, ok, constant = trig_roots(lambda t: np.cos(t) - 0.5, 1, degree=1)
>>> sorted(np.degrees(q[0][ok[0]]).round(9).tolist())
[-60.0, 60.0]
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["cos_sin", "two_rotations", "trig_roots", "trig_degree", "poly_roots",
           "poly_degree", "rz", "rx_matrix"]

#: A root z of the polynomial in e^{iθ} counts as real when | |z| − 1 | is at most this.
ROOT_TOL = 1e-6
#: A coefficient is dropped (the degree lowered) when it is at most this fraction of
#: the largest, for every target of the batch.
COEF_TOL = 1e-12
#: Newton steps on each real root.
NEWTON_STEPS = 2


def rz(theta: np.ndarray) -> np.ndarray:
    """Rotations about z, shape ``theta.shape + (3, 3)``."""
    c, s = np.cos(theta), np.sin(theta)
    R = np.zeros(np.shape(theta) + (3, 3))
    R[..., 0, 0], R[..., 0, 1], R[..., 1, 0], R[..., 1, 1] = c, -s, s, c
    R[..., 2, 2] = 1.0
    return R


def rx_matrix(ca: float, sa: float) -> np.ndarray:
    """The rotation about x of cosine ``ca`` and sine ``sa`` (3×3)."""
    return np.array([[1.0, 0.0, 0.0], [0.0, ca, -sa], [0.0, sa, ca]])


def cos_sin(A: np.ndarray, B: np.ndarray, C: np.ndarray, *,
            scale: "float | np.ndarray" = 1.0, tol: float = 1e-9
            ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Solutions θ of ``A cos θ + B sin θ = C`` (arrays of one shape S).

    ``scale`` is the size A, B and C are made of (1 for products of unit vectors):
    r = hypot(A, B) ≤ ``tol`` × ``scale`` is degenerate, θ then free when
    |C| ≤ ``tol`` × ``scale`` (else no solution).

    Returns
    -------
    theta : ndarray, shape S + (2,)
        ``φ + acos(C/r)`` and ``φ − acos(C/r)`` (φ = atan2(B, A)); 0 where θ is free.
    ok : ndarray of bool, shape S + (2,)
        The solution is real: |C| ≤ r (1 + ``tol``), or θ free (the first only).
    free : ndarray of bool, shape S
    """
    r = np.hypot(A, B)
    degenerate = r <= tol * scale
    free = degenerate & (np.abs(C) <= tol * scale)
    with np.errstate(invalid="ignore", divide="ignore"):
        x = C / np.where(degenerate, 1.0, r)
    real = (np.abs(x) <= 1 + tol) & ~degenerate
    half = np.arccos(np.clip(x, -1.0, 1.0))
    phi = np.arctan2(B, A)
    theta = np.stack([phi + half, phi - half], axis=-1)
    theta = np.where(degenerate[..., None], 0.0, theta)
    ok = np.stack([real | free, real], axis=-1)
    return theta, ok, free


def two_rotations(P1: np.ndarray, v: np.ndarray, u: np.ndarray, *, tol: float = 1e-9,
                  sample: "np.ndarray | None" = None, fixed: "np.ndarray | None" = None
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """θa, θb with ``P1ᵀ Rz(−θa) v = Rz(θb) u`` (Paden–Kahan subproblem 2).

    ``P1`` (3, 3) is the fixed rotation between the two axes, ``v`` (..., 3) and
    ``u`` (3,) or (..., 3) unit vectors. The z row gives ``A cos θa + B sin θa = C``
    (:func:`cos_sin`); θb then turns ``u`` onto the rest.

    Returns
    -------
    theta_a, theta_b : ndarray, shape (..., 2)
    ok : ndarray of bool, shape (..., 2)
    free : ndarray of bool, shape (...)
        θa is free (``v`` on the first axis and ``u`` on ``P1 z``: the pole); the
        sample returned is then θa = ``sample`` (shape (...), default 0).

    With ``fixed`` (shape (...)), θa is that value and θb the one that brings ``u``
    nearest to ``v`` (the first solution; the second not ok): exact when ``v`` can
    be reached with that θa, else the least angle between them.
    """
    e = P1[:, 2]
    u = np.broadcast_to(u, v.shape)
    A = e[0] * v[..., 0] + e[1] * v[..., 1]
    B = e[0] * v[..., 1] - e[1] * v[..., 0]
    C = u[..., 2] - e[2] * v[..., 2]
    ta, ok, free = cos_sin(A, B, C, tol=tol)
    if sample is not None:
        ta = np.where(free[..., None], np.asarray(sample)[..., None], ta)
    if fixed is not None:
        ta = np.broadcast_to(np.asarray(fixed, dtype=float)[..., None], ta.shape).copy()
        ok = np.zeros(ta.shape, dtype=bool)
        ok[..., 0] = True
    c, s = np.cos(ta), np.sin(ta)
    vx, vy, vz = v[..., 0, None], v[..., 1, None], v[..., 2, None]
    x = np.stack([c * vx + s * vy, c * vy - s * vx, np.broadcast_to(vz, c.shape)], -1)
    m = (x.reshape(-1, 3) @ P1).reshape(x.shape)              # rows: P1ᵀ Rz(−θa) v
    tb = (np.arctan2(m[..., 1], m[..., 0])
          - np.arctan2(u[..., 1], u[..., 0])[..., None])
    return ta, tb, ok, free


def _real_roots(coef: np.ndarray) -> np.ndarray:
    """Complex roots (N, D) of the polynomials of ``coef`` (N, D + 1), highest first,
    the leading coefficient nonzero: the eigenvalues of their companion matrices."""
    N, D = coef.shape[0], coef.shape[1] - 1
    if D == 0:
        return np.zeros((N, 0), dtype=complex)
    comp = np.zeros((N, D, D), dtype=coef.dtype)
    comp[:, 0, :] = -coef[:, 1:] / coef[:, :1]
    comp[:, np.arange(1, D), np.arange(D - 1)] = 1.0
    return np.linalg.eigvals(comp)


def _trim(c: np.ndarray, top: Callable[[np.ndarray], np.ndarray]) -> bool:
    """Whether the leading degree is negligible for every target (``top(c)`` the
    absolute leading coefficient of each target at the current degree)."""
    big = np.abs(c).max(axis=1)
    return bool(np.all(top(c) <= COEF_TOL * np.maximum(big, 1e-300)))


def _trig_coefficients(f, N: int, degree: int) -> np.ndarray:
    """c_k of ``f`` (N, M), k = 0, 1, …, −1 (the FFT order), from M = 2·degree + 2
    samples over the turn."""
    M = 2 * degree + 2
    grid = 2 * np.pi * np.arange(M) / M
    return np.fft.fft(f(np.broadcast_to(grid, (N, M))), axis=1) / M


def trig_degree(f: Callable[[np.ndarray], np.ndarray], N: int, degree: int = 2) -> int:
    """The degree of the trigonometric polynomials ``f`` (at most ``degree``): the
    highest whose coefficient is above :data:`COEF_TOL` of the largest for some of
    the N targets (what :func:`trig_roots` is given as ``exact``)."""
    F = _trig_coefficients(f, N, degree)
    D = degree
    while D > 0 and _trim(F, lambda c, D=D: np.abs(c[:, D])):
        D -= 1
    return D


def trig_roots(f: Callable[[np.ndarray], np.ndarray], N: int, degree: int = 2,
               sample: "np.ndarray | None" = None, exact: bool = False
               ) -> tuple[np.ndarray, np.ndarray, bool]:
    """The real roots of ``f``, a trigonometric polynomial of degree ≤ ``degree`` in θ.

    ``f`` maps an (N, M) array of angles to the (N, M) values of the N targets'
    polynomials. Returns ``(theta, ok, constant)``: the roots (N, 2·max(degree, 2)) (radians,
    in (−π, π]) and which are real; ``constant`` True when ``f`` does not depend on
    θ for any target (θ is then free where f = 0, and nowhere else: the "roots"
    returned are ``sample`` (N,), default 0, and three more values spread over the
    turn, for the caller to verify). ``exact``: ``degree`` is the degree
    (:func:`trig_degree`), not only a bound. Degree 1 is solved by :func:`cos_sin`,
    degree 2 by the eigenvalues of the companion matrix of z²·f.
    """
    F = _trig_coefficients(f, N, degree)
    D = degree
    while not exact and D > 0 and _trim(F, lambda c, D=D: np.abs(c[:, D])):
        D -= 1
    out = np.zeros((N, 2 * max(degree, 2)))
    ok = np.zeros(out.shape, dtype=bool)
    if D == 0:
        return _constant(out, ok, sample, 2 * np.pi / out.shape[1])
    rows = _row_degrees(np.abs(F[:, :D + 1]), D, exact)
    for d in np.unique(rows).tolist():               # targets of one degree together
        i = np.flatnonzero(rows == d)
        if d == 0:                                   # a target that is constant: a root
            ok[i, 0] = np.abs(F[i, 0]) <= COEF_TOL   # everywhere (sampled) or none
            out[i, 0] = 0.0 if sample is None else np.asarray(sample)[i]
        else:
            out[i, :2 * d], ok[i, :2 * d] = _trig_solve(F[i], d)
    return out, ok, False


def _row_degrees(C: np.ndarray, D: int, exact: bool) -> np.ndarray:
    """Each target's degree (N,) from its absolute coefficients ``C`` (N, D + 1),
    lowest first: ``D`` for all when ``exact``."""
    if exact:
        return np.full(len(C), D)
    big = np.maximum(C.max(axis=1, keepdims=True), 1e-300)
    above = C > COEF_TOL * big
    return np.where(above.any(axis=1), D - np.argmax(above[:, ::-1], axis=1), 0)


def _trig_solve(F: np.ndarray, D: int) -> tuple[np.ndarray, np.ndarray]:
    """The 2D roots and which are real of the trigonometric polynomials of degree
    ``D`` ≥ 1 whose coefficients are ``F`` (FFT order)."""
    M = F.shape[1]
    if D == 1:                        # c0 + 2 Re(c1 e^{iθ}) = 0
        A, B, C = 2 * F[:, 1].real, -2 * F[:, 1].imag, -F[:, 0].real
        th, good, _ = cos_sin(A, B, C, scale=np.maximum(np.hypot(A, B), np.abs(C)))
        return np.remainder(th + np.pi, 2 * np.pi) - np.pi, good
    k = np.arange(D, -D - 1, -1)                      # degree D down to −D
    coef = F[:, k % M]                                 # z^D f(z) highest first
    z = _real_roots(coef)
    keep = np.abs(np.abs(z) - 1.0) <= ROOT_TOL
    theta = np.angle(z)
    for _ in range(NEWTON_STEPS):                      # Newton on Re Σ c_k e^{ikθ}
        e = np.exp(1j * theta[..., None] * k)
        val = (coef[:, None, :] * e).sum(-1).real
        der = (coef[:, None, :] * e * 1j * k).sum(-1).real
        step = np.where(np.abs(der) > 0, val / np.where(der == 0, 1.0, der), 0.0)
        theta = theta - np.clip(step, -0.1, 0.1)
    return np.remainder(theta + np.pi, 2 * np.pi) - np.pi, keep


def _constant(out: np.ndarray, ok: np.ndarray, sample, spread: float) -> tuple:
    """The candidates of a polynomial that does not depend on its variable:
    ``sample`` (default 0) and values ``spread`` apart from it, one a slot."""
    K = out.shape[1]
    out[:] = (0.0 if sample is None else np.asarray(sample)[:, None]) + spread * (
        np.arange(K) - (np.arange(K) > K // 2) * K)
    ok[:] = True
    return out, ok, True


def _poly_coefficients(f, N: int, degree: int, scale: float) -> np.ndarray:
    """Coefficients (N, degree + 1), highest first, of ``f`` in x / ``scale``, from
    degree + 1 Chebyshev samples."""
    M = degree + 1
    y = np.cos(np.pi * (np.arange(M) + 0.5) / M)
    return np.linalg.solve(np.vander(y, M), f(np.broadcast_to(y * scale, (N, M))).T).T


def poly_degree(f: Callable[[np.ndarray], np.ndarray], N: int, degree: int,
                scale: float) -> int:
    """The degree of the polynomials ``f`` (at most ``degree``), as
    :func:`trig_degree`."""
    coef = _poly_coefficients(f, N, degree, scale)
    D = degree
    while D > 0 and _trim(coef[:, degree - D:], lambda c: np.abs(c[:, 0])):
        D -= 1
    return D


def poly_roots(f: Callable[[np.ndarray], np.ndarray], N: int, degree: int, scale: float,
               sample: "np.ndarray | None" = None, spread: float | None = None,
               exact: bool = False) -> tuple[np.ndarray, np.ndarray, bool]:
    """The real roots of ``f``, a polynomial of degree ≤ ``degree`` in a length x.

    ``f`` maps an (N, M) array of lengths to values, as for :func:`trig_roots`;
    ``scale`` is a typical length (the fit is in x / scale). Returns ``(x, ok,
    constant)``, the roots of shape (N, max(degree, 4)), as for :func:`trig_roots` (the
    samples of a constant polynomial ``spread`` apart in all, default ``scale``;
    ``exact`` as there). Degree 1 and 2 are solved directly, higher ones by the
    eigenvalues of the companion matrix.
    """
    coef = _poly_coefficients(f, N, degree, scale)
    D = degree
    while not exact and D > 0 and _trim(coef[:, degree - D:], lambda c: np.abs(c[:, 0])):
        D -= 1
    out = np.zeros((N, max(degree, 4)))
    ok = np.zeros(out.shape, dtype=bool)
    if D == 0:
        return _constant(out, ok, sample, (scale if spread is None else spread)
                         / out.shape[1])
    c = coef[:, degree - D:]
    rows = _row_degrees(np.abs(c[:, ::-1]), D, exact)
    for d in np.unique(rows).tolist():               # targets of one degree together
        i = np.flatnonzero(rows == d)
        if d == 0:
            ok[i, 0] = np.abs(c[i, -1]) <= COEF_TOL
            out[i, 0] = 0.0 if sample is None else np.asarray(sample)[i]
        else:
            r, good = _poly_solve(c[i][:, D - d:])
            out[i, :d], ok[i, :d] = r * scale, good
    return out, ok, False


def _poly_solve(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The real roots (in x / scale) and which are real of the polynomials ``c``
    (N, D + 1), highest first, leading coefficients nonzero."""
    D = c.shape[1] - 1
    if D <= 2:
        return _low_roots(c)
    z = _real_roots(c)
    keep = np.abs(z.imag) <= ROOT_TOL * np.maximum(1.0, np.abs(z))
    r = z.real
    p = np.arange(D, -1, -1)
    for _ in range(NEWTON_STEPS):
        P = r[..., None] ** p
        val = (c[:, None, :] * P).sum(-1)
        der = (c[:, None, :-1] * p[:-1] * r[..., None] ** (p[:-1] - 1)).sum(-1)
        r = r - np.where(der != 0, val / np.where(der == 0, 1.0, der), 0.0)
    return r, keep


def _low_roots(c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The real roots (N, D) of linear (D = 1) or quadratic (D = 2) polynomials
    ``c`` (N, D + 1), highest first, and which are real (the quadratic by the
    formula that does not cancel)."""
    if c.shape[1] == 2:
        return (-c[:, 1] / c[:, 0])[:, None], np.ones((len(c), 1), dtype=bool)
    a, b, k = c[:, 0], c[:, 1], c[:, 2]
    disc = b * b - 4 * a * k
    ok = disc >= -ROOT_TOL * np.maximum(b * b, np.abs(4 * a * k))
    q = -0.5 * (b + np.copysign(np.sqrt(np.maximum(disc, 0.0)), b))
    with np.errstate(divide="ignore", invalid="ignore"):
        r = np.stack([q / a, np.where(q != 0, k / np.where(q == 0, 1.0, q), 0.0)], 1)
    return r, np.stack([ok, ok], 1)
