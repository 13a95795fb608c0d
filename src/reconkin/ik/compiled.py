"""The compiled solver: the Levenberg–Marquardt attempt of :mod:`reconkin.ik.solver`, in C.

One shared library per number of joints n serves every machine with n joints: the DH
values, the joint types (the paper's ``R_i``, ``T_i`` of eq. 3), the base and tool
frames, the limits and the scales are run-time inputs, so no code is generated or
compiled per machine (the paper's unified model, eq. 18/19, used as it is meant:
one formula for every structure). The library is compiled once and kept on disk
(:mod:`reconkin.kernel_cache`), then loaded in every later process.

Where the C comes from:

* the kinematics (eq. 1 link transforms, the chain, the tool frame, the vector-method
  columns of eq. 14–17/19 at the tool point) are **generated** from
  :mod:`reconkin.kinematics` itself, run over the algebra of C expressions of
  :mod:`reconkin.cemit`: every operation the generic equations perform becomes one
  line of C. There is no second, hand-written copy of the equations;
* the iteration (damping, gain ratio, active set at the limits, stall rules) and the
  task error rows follow :func:`reconkin.ik.solver._attempt_one` and
  :func:`reconkin.tasks.error_rows` step by step, in :data:`_LM_SOURCE`. The tests
  run both on the same targets and compare the results.

The damped normal equations are solved by Cholesky (the Python iteration uses
NumPy's LU): the two agree to rounding, so their iterates agree to rounding until a
decision (accept or reject a step) falls within rounding of its threshold.

Nothing from a machine file reaches the C source: the source depends on n alone.
"""

from __future__ import annotations

import ctypes
import os
import threading
import warnings
from functools import lru_cache

import numpy as np

from ..cemit import Lines
from ..display import one_line
from ..errors import MachineError
from ..kinematics import chain, compose, position_of, rotation_of, vector_columns

__all__ = ["available", "library", "Solver", "TASK_CODES"]

#: The task codes of the C entry points.
TASK_CODES = {"pose": 0, "position": 1, "tool-axis": 2}

#: Largest number of joints of the compiled solver (the scratch arrays are sized by n).
MAX_JOINTS = 32


# --- generated kinematics ------------------------------------------------------------

def _kinematics_source(n: int) -> str:
    """C of ``rk_kin``: tool pose (rotation, position) and the world-frame Jacobian
    columns of the tool point at ``q``, from :mod:`reconkin.kinematics` over C
    expressions. Inputs: ``P`` (7 per joint: θ, d, a, K_s, K_c, R, T), ``base`` and
    ``tool`` (12 each, 3×4 row-major), ``q``; outputs ``R`` (9), ``p`` (3), ``J``
    (6 per column: v, ω)."""
    out = Lines()
    alg = out.algebra
    pre = []
    links, weights = [], []
    for i in range(n):
        # eq. 3: the joint variable adds to θ (R_i = 1) or to d (T_i = 1)
        pre.append(f"    const double th{i} = P[{7 * i}] + P[{7 * i + 5}] * q[{i}];")
        pre.append(f"    const double d{i} = P[{7 * i + 1}] + P[{7 * i + 6}] * q[{i}];")
        pre.append(f"    const double c{i} = cos(th{i}), s{i} = sin(th{i});")
        links.append((out.name(f"c{i}"), out.name(f"s{i}"), out.name(f"d{i}"),
                      out.name(f"P[{7 * i + 2}]"), out.name(f"P[{7 * i + 3}]"),
                      out.name(f"P[{7 * i + 4}]")))
        weights.append((out.name(f"P[{7 * i + 5}]"), out.name(f"P[{7 * i + 6}]")))
    base = tuple(out.name(f"base[{k}]") for k in range(12))
    tool = tuple(out.name(f"tool[{k}]") for k in range(12))
    frames = chain(links, alg, base)
    T = compose(frames[-1], tool)
    p = position_of(T)
    columns = vector_columns(frames, weights, alg, p)
    body = [f"    R[{k}] = {x.code};" for k, x in enumerate(rotation_of(T))]
    body += [f"    p[{k}] = {x.code};" for k, x in enumerate(p)]
    body += [f"    J[{6 * j + r}] = {x.code};" for j, col in enumerate(columns)
             for r, x in enumerate(col)]
    return "\n".join([
        "static void rk_kin(const double *P, const double *base, const double *tool,",
        "                   const double *q, double *R, double *p, double *J)",
        "{", *pre, *out.lines, *body, "}"])


# --- the iteration -------------------------------------------------------------------

#: The C of the iteration and the task errors; ``rk_kin`` and ``NJ`` come before it.
#: Constants and rules as in reconkin.ik.solver; error rows as reconkin.tasks.error_rows.
_LM_SOURCE = r"""
#define MU0 %(mu0)r
#define BIAS %(bias)r
#define MU_MIN %(mu_min)r
#define MU_MAX %(mu_max)r
#define STALL_STEPS %(stall)d
#define WINDOW %(window)d
#define ACTIVE_SET %(active)d

/* the machine block: n, L, P (7n), base (12), tool (12), lo (n), hi (n), cs (n) */
typedef struct { const double *P, *base, *tool, *lo, *hi, *cs; double L; } machine_t;

static void unpack(const double *m, machine_t *M)
{
    M->L = m[1];
    M->P = m + 2; M->base = M->P + 7 * NJ; M->tool = M->base + 12;
    M->lo = M->tool + 12; M->hi = M->lo + NJ; M->cs = M->hi + NJ;
}

/* reconkin.frames.rotation_log */
static void rotation_log(const double *M, double *w)
{
    double v0 = 0.5 * (M[7] - M[5]), v1 = 0.5 * (M[2] - M[6]), v2 = 0.5 * (M[3] - M[1]);
    double s = sqrt(v0 * v0 + v1 * v1 + v2 * v2);
    double c = 0.5 * (M[0] + M[4] + M[8] - 1.0);
    c = c < -1.0 ? -1.0 : (c > 1.0 ? 1.0 : c);
    double angle = atan2(s, c);
    if (s > 1e-6 || c > 0) {
        double f = s > 0 ? angle / s : 0.0;
        w[0] = v0 * f; w[1] = v1 * f; w[2] = v2 * f;
        return;
    }
    double B[9];
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++)
            B[3 * i + j] = (0.5 * (M[3 * i + j] + M[3 * j + i]) - (i == j ? c : 0.0)) / (1.0 - c);
    int k = 0;
    if (B[4] > B[0]) k = 1;
    if (B[8] > B[4 * k]) k = 2;
    double r = sqrt(B[4 * k] > 1e-300 ? B[4 * k] : 1e-300);
    double u0 = B[k] / r, u1 = B[3 + k] / r, u2 = B[6 + k] / r;
    if (u0 * v0 + u1 * v1 + u2 * v2 < 0) { u0 = -u0; u1 = -u1; u2 = -u2; }
    w[0] = u0 * angle; w[1] = u1 * angle; w[2] = u2 * angle;
}

/* reconkin.tasks.error_rows: the rows of the task error (3, 6 or 5) */
static int error_rows(int task, const double *R, const double *p, const double *T,
                      double *e)
{
    e[0] = T[3] - p[0]; e[1] = T[7] - p[1]; e[2] = T[11] - p[2];
    if (task == 1) return 3;
    if (task == 0) {
        const double t00 = T[0], t01 = T[1], t02 = T[2], t10 = T[4], t11 = T[5],
            t12 = T[6], t20 = T[8], t21 = T[9], t22 = T[10];
        const double r00 = R[0], r01 = R[1], r02 = R[2], r10 = R[3], r11 = R[4],
            r12 = R[5], r20 = R[6], r21 = R[7], r22 = R[8];
        double m01 = t00 * r10 + t01 * r11 + t02 * r12;
        double m02 = t00 * r20 + t01 * r21 + t02 * r22;
        double m10 = t10 * r00 + t11 * r01 + t12 * r02;
        double m12 = t10 * r20 + t11 * r21 + t12 * r22;
        double m20 = t20 * r00 + t21 * r01 + t22 * r02;
        double m21 = t20 * r10 + t21 * r11 + t22 * r12;
        double trace = (t00 * r00 + t01 * r01 + t02 * r02 + t10 * r10 + t11 * r11
                        + t12 * r12 + t20 * r20 + t21 * r21 + t22 * r22);
        double vx = 0.5 * (m21 - m12), vy = 0.5 * (m02 - m20), vz = 0.5 * (m10 - m01);
        double s = sqrt(vx * vx + vy * vy + vz * vz), c = 0.5 * (trace - 1.0);
        if (s > 1e-6 || c > 0) {
            double f = s > 0 ? atan2(s, c) / s : 0.0;
            e[3] = vx * f; e[4] = vy * f; e[5] = vz * f;
        } else {                                  /* near a half turn: R* R^T in full */
            double M[9];
            for (int i = 0; i < 3; i++)
                for (int j = 0; j < 3; j++)
                    M[3 * i + j] = T[4 * i] * R[3 * j] + T[4 * i + 1] * R[3 * j + 1]
                                   + T[4 * i + 2] * R[3 * j + 2];
            rotation_log(M, e + 3);
        }
        return 6;
    }
    const double zx = R[2], zy = R[5], zz = R[8], tx = T[2], ty = T[6], tz = T[10];
    double ux = zy * tz - zz * ty, uy = zz * tx - zx * tz, uz = zx * ty - zy * tx;
    double s = sqrt(ux * ux + uy * uy + uz * uz), w0, w1, w2;
    double c = zx * tx + zy * ty + zz * tz;
    if (s > 1e-12) {
        double f = atan2(s, c) / s;
        w0 = ux * f; w1 = uy * f; w2 = uz * f;
    } else if (c > 0) {                    /* reconkin.frames.rotation_vector_between */
        w0 = w1 = w2 = 0.0;
    } else {
        double angle = atan2(s, c), a0 = fabs(zx), a1 = fabs(zy), a2 = fabs(zz);
        int k = 0;
        if (a1 < a0) k = 1;
        if (a2 < (k ? a1 : a0)) k = 2;
        double e0 = k == 0, e1 = k == 1, e2 = k == 2;
        double p0 = zy * e2 - zz * e1, p1 = zz * e0 - zx * e2, p2 = zx * e1 - zy * e0;
        double r = sqrt(p0 * p0 + p1 * p1 + p2 * p2);
        w0 = p0 / r * angle; w1 = p1 / r * angle; w2 = p2 / r * angle;
    }
    e[3] = w0 * R[1] + w1 * R[4] + w2 * R[7];
    e[4] = -(w0 * R[0] + w1 * R[3] + w2 * R[6]);
    return 5;
}

/* error, E and residuals at R, p: reconkin.ik.solver._scaled_error */
static int scaled_error(const machine_t *M, int task, const double *R, const double *p,
                        const double *T, double *e, double *E, double *pos, double *ang)
{
    int rows = error_rows(task, R, p, T, e);
    double L = M->L, pos2 = e[0] * e[0] + e[1] * e[1] + e[2] * e[2], ang2 = 0.0;
    for (int r = 3; r < rows; r++) ang2 += e[r] * e[r];
    e[0] /= L; e[1] /= L; e[2] /= L;
    *E = 0.5 * (pos2 / (L * L) + ang2);
    *pos = sqrt(pos2); *ang = sqrt(ang2);
    return rows;
}

/* the scaled task Jacobian, transposed (NJ x rows): reconkin.ik.solver._scaled_columns */
static void scaled_columns(const machine_t *M, int task, const double *R, const double *J,
                           double *Jt)
{
    double L = M->L;
    for (int j = 0; j < NJ; j++) {
        const double *c = J + 6 * j;
        double s = M->cs[j], k = s / L, *o = Jt + 6 * j;
        o[0] = c[0] * k; o[1] = c[1] * k; o[2] = c[2] * k;
        if (task == 0) { o[3] = c[3] * s; o[4] = c[4] * s; o[5] = c[5] * s; }
        else if (task == 2) {
            o[3] = (c[3] * R[1] + c[4] * R[4] + c[5] * R[7]) * s;
            o[4] = -(c[3] * R[0] + c[4] * R[3] + c[5] * R[6]) * s;
        }
    }
}

/* A = Jt Jt^T (+ lam on the diagonal), g = Jt e; rows of Jt in held[] count as zero */
static void normal(const double *Jt, const double *e, int rows, const int *held, double lam,
                   double *A, double *g)
{
    for (int i = 0; i < NJ; i++) {
        double gi = 0.0;
        if (!held[i]) for (int r = 0; r < rows; r++) gi += Jt[6 * i + r] * e[r];
        g[i] = gi;
        for (int j = 0; j <= i; j++) {
            double a = 0.0;
            if (!held[i] && !held[j])
                for (int r = 0; r < rows; r++) a += Jt[6 * i + r] * Jt[6 * j + r];
            A[NJ * i + j] = A[NJ * j + i] = a;
        }
        A[NJ * i + i] += lam;
    }
}

/* solve A h = g, A symmetric positive definite (Cholesky, in place); 0 if not SPD */
static int solve_spd(double *A, const double *g, double *h)
{
    for (int j = 0; j < NJ; j++) {
        double d = A[NJ * j + j];
        for (int k = 0; k < j; k++) d -= A[NJ * j + k] * A[NJ * j + k];
        if (!(d > 0)) return 0;
        d = sqrt(d);
        A[NJ * j + j] = d;
        for (int i = j + 1; i < NJ; i++) {
            double x = A[NJ * i + j];
            for (int k = 0; k < j; k++) x -= A[NJ * i + k] * A[NJ * j + k];
            A[NJ * i + j] = x / d;
        }
    }
    for (int i = 0; i < NJ; i++) {
        double x = g[i];
        for (int k = 0; k < i; k++) x -= A[NJ * i + k] * h[k];
        h[i] = x / A[NJ * i + i];
    }
    for (int i = NJ - 1; i >= 0; i--) {
        double x = h[i];
        for (int k = i + 1; k < NJ; k++) x -= A[NJ * k + i] * h[k];
        h[i] = x / A[NJ * i + i];
    }
    return 1;
}

/* one attempt from q (in/out: the last accepted point); out: success, iterations,
   position and angle residuals, E.  reconkin.ik.solver._attempt_one, step by step. */
static void attempt(const machine_t *M, int task, const double *T, double tol_p,
                    double tol_a, int max_it, double *q, double *out)
{
    double R[9], p[3], J[6 * NJ], Jt[6 * NJ], e[6], A[NJ * NJ], g[NJ], h[NJ];
    double qn[NJ], raw[NJ], Rn[9], pn[3], Jn[6 * NJ], en[6], gl[NJ];
    int held[NJ], none[NJ];
    double E, pos, ang, En, posn, angn;
    const double *lo = M->lo, *hi = M->hi, *cs = M->cs;
    for (int j = 0; j < NJ; j++) none[j] = 0;
    rk_kin(M->P, M->base, M->tool, q, R, p, J);
    int rows = scaled_error(M, task, R, p, T, e, &E, &pos, &ang);
    out[0] = 0; out[1] = 0; out[2] = pos; out[3] = ang; out[4] = E;
    if (pos <= tol_p && ang <= tol_a) { out[0] = 1; return; }
    scaled_columns(M, task, R, J, Jt);
    double mu = MU0, nu = 2.0, E_ref = E;
    int flat = 0, touching = 0;
    for (int j = 0; j < NJ; j++) if (q[j] <= lo[j] || q[j] >= hi[j]) touching = ACTIVE_SET;
    int it;
    for (it = 1; it <= max_it; it++) {
        if (it %% WINDOW == 0) {
            if (E > 0.5 * E_ref) { it -= 1; goto fail; }
            E_ref = E;
        }
        double lam = mu * (E + BIAS);
        normal(Jt, e, rows, none, lam, A, g);
        if (!solve_spd(A, g, h)) goto fail;
        for (int j = 0; j < NJ; j++) gl[j] = g[j];
        int nheld = 0;
        if (touching) {
            for (int j = 0; j < NJ; j++) {
                held[j] = (q[j] <= lo[j] && h[j] < 0) || (q[j] >= hi[j] && h[j] > 0);
                nheld += held[j];
            }
            if (nheld) {
                normal(Jt, e, rows, held, lam, A, gl);
                if (!solve_spd(A, gl, h)) goto fail;
            }
        }
        int clipped = 0;
        for (int j = 0; j < NJ; j++) {
            double x = q[j] + h[j] * cs[j];
            raw[j] = x;
            x = lo[j] > x ? lo[j] : x;
            x = hi[j] < x ? hi[j] : x;
            qn[j] = x;
            clipped |= (x != raw[j]);
        }
        rk_kin(M->P, M->base, M->tool, qn, Rn, pn, Jn);
        scaled_error(M, task, Rn, pn, T, en, &En, &posn, &angn);
        if (En < E) {
            double pred = 0.0;
            for (int j = 0; j < NJ; j++) pred += h[j] * (lam * h[j] + gl[j]);
            double rho = pred > 0 ? (E - En) / (0.5 * pred) : 1.0;
            double t = 2.0 * rho - 1.0, f = 1.0 - t * t * t;
            f = f > 1.0 / 3.0 ? f : 1.0 / 3.0;
            mu = mu * f > MU_MIN ? mu * f : MU_MIN;
            nu = 2.0;
            flat = En < E * (1 - 1e-4) ? 0 : flat + 1;
            for (int j = 0; j < NJ; j++) q[j] = qn[j];
            for (int r = 0; r < 6; r++) e[r] = en[r];
            E = En; pos = posn; ang = angn;
            touching = ACTIVE_SET && (clipped || nheld);
            if (pos <= tol_p && ang <= tol_a) {
                out[0] = 1; out[1] = it; out[2] = pos; out[3] = ang; out[4] = E;
                return;
            }
            for (int k = 0; k < 9; k++) R[k] = Rn[k];
            scaled_columns(M, task, R, Jn, Jt);
        } else {
            flat += 1;
            mu = mu * nu; nu = nu * 2.0;
            if (mu >= MU_MAX) goto fail;
        }
        if (flat >= STALL_STEPS) goto fail;
    }
    it = max_it;
fail:
    if (it > max_it) it = max_it;
    out[0] = 0; out[1] = it; out[2] = pos; out[3] = ang; out[4] = E;
}

/* N attempts: targets T (N, 4, 4), q (N, NJ) in/out, out (N, 5) */
void rk_attempts(const double *machine, long N, const double *T, double *q, double *out,
                 int task, int max_it, double tol_p, double tol_a)
{
    machine_t M;
    unpack(machine, &M);
    for (long k = 0; k < N; k++)
        attempt(&M, task, T + 16 * k, tol_p, tol_a, max_it, q + NJ * k, out + 5 * k);
}

/* attempts at one target T (4, 4) from the K starts S (K, NJ) in order, until one
   succeeds: q_out, out (success, iterations of all, position and angle residuals and
   E of the successful attempt or else of the one of least E, attempts made) */
void rk_restarts(const double *machine, const double *T, long K, const double *S,
                 double *q_out, double *out, int task, int max_it, double tol_p,
                 double tol_a)
{
    machine_t M;
    unpack(machine, &M);
    double q[NJ], o[5];
    long its = 0;
    int have = 0;
    out[0] = 0; out[5] = (double)K;
    for (long k = 0; k < K; k++) {
        for (int j = 0; j < NJ; j++) q[j] = S[NJ * k + j];
        attempt(&M, task, T, tol_p, tol_a, max_it, q, o);
        its += (long)o[1];
        if (o[0] == 1 || !have || o[4] < out[4]) {
            have = 1;
            for (int j = 0; j < NJ; j++) q_out[j] = q[j];
            out[2] = o[2]; out[3] = o[3]; out[4] = o[4];
        }
        if (o[0] == 1) { out[0] = 1; out[5] = (double)(k + 1); break; }
    }
    out[1] = (double)its;
}

/* tool poses (N, 12: 3x4 row-major) and world-frame Jacobians (N, NJ, 6) of the tool
   point at the joint values Q (N, NJ) */
void rk_pose_jacobian(const double *machine, long N, const double *Q, double *T, double *J)
{
    machine_t M;
    unpack(machine, &M);
    double R[9], p[3];
    for (long k = 0; k < N; k++) {
        rk_kin(M.P, M.base, M.tool, Q + NJ * k, R, p, J + 6 * NJ * k);
        double *t = T + 12 * k;
        t[0] = R[0]; t[1] = R[1]; t[2] = R[2]; t[3] = p[0];
        t[4] = R[3]; t[5] = R[4]; t[6] = R[5]; t[7] = p[1];
        t[8] = R[6]; t[9] = R[7]; t[10] = R[8]; t[11] = p[2];
    }
}
"""


def source(n: int) -> str:
    """The whole C source of the solver for ``n`` joints."""
    from . import constants as s
    lm = _LM_SOURCE % {"mu0": s._MU0, "bias": s._BIAS, "mu_min": s._MU_MIN,
                       "mu_max": s._MU_MAX, "stall": s._STALL_STEPS,
                       "window": s._WINDOW, "active": int(s._ACTIVE_SET)}
    return "\n".join(["/* reconkin: the compiled inverse-kinematics solver, "
                      f"{n} joints (generated) */",
                      "#include <math.h>", f"#define NJ {n}", "",
                      _kinematics_source(n), lm])


def available() -> bool:
    """Whether a C compiler is found (the compiled solver can then be built); looked
    up once per value of ``$CC`` and ``$PATH``. A ``$CC`` that is set but not found
    is said in one warning line (the default backends then answer without compiled
    code, as with no compiler at all)."""
    return _available(os.environ.get("CC", ""), os.environ.get("PATH", ""))


@lru_cache(maxsize=8)
def _available(cc: str, path: str) -> bool:
    from ..kernel_cache import find_compiler
    try:
        find_compiler()
    except MachineError as exc:
        if cc.strip():
            warnings.warn(f"reconkin: {one_line(exc, 300)}; no compiled code, the "
                          f"reference answers", RuntimeWarning, stacklevel=4)
        return False
    return True


@lru_cache(maxsize=None)
def library(n: int) -> ctypes.CDLL:
    """The compiled solver for ``n`` joints: built on first use (cached on disk),
    loaded once per process.

    Raises
    ------
    MachineError
        No C compiler, or the build failed.
    """
    from ..kernel_cache import find_compiler, opened_library
    if not 1 <= n <= MAX_JOINTS:
        raise MachineError(f"the compiled solver takes 1 to {MAX_JOINTS} joints, got {n}")
    with opened_library(source(n), find_compiler(),
                        extra_flags=("-fno-math-errno",)) as opened:
        lib = opened.cdll("rk_attempts", "rk_restarts", "rk_pose_jacobian")
    p, i, d, lng = ctypes.c_void_p, ctypes.c_int, ctypes.c_double, ctypes.c_long
    lib.rk_attempts.argtypes = [p, lng, p, p, p, i, i, d, d]
    lib.rk_attempts.restype = None
    lib.rk_restarts.argtypes = [p, p, lng, p, p, p, i, i, d, d]
    lib.rk_restarts.restype = None
    lib.rk_pose_jacobian.argtypes = [p, lng, p, p, p]
    lib.rk_pose_jacobian.restype = None
    return lib


_IDENTITY = (1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0)


class _Scratch(threading.local):
    """The buffers of one attempt, one set per thread (ctypes releases the GIL during
    the call, so threads that shared them would overwrite each other's), with their
    addresses."""

    def __init__(self, n: int) -> None:
        self.q, self.T, self.out = np.empty(n), np.empty(16), np.empty(5)
        self.addr = (self.q.ctypes.data, self.T.ctypes.data, self.out.ctypes.data)


class Solver:
    """The compiled solver bound to one machine: its machine block (DH values, types,
    base, tool, limits, scales) packed once. Every method may be called from several
    threads at once: the block is only read, and each call writes its own buffers.

    Parameters
    ----------
    ctx : reconkin.ik.solver._Context
        The machine's solver constants.
    """

    def __init__(self, ctx) -> None:
        machine = ctx.machine
        n = machine.n
        self.n = n
        self.lib = library(n)
        P = []
        for row in machine.dh:
            rot, th, d, a, ca, sa = row
            P += [th, d, a, sa, ca, 1.0 if rot else 0.0, 0.0 if rot else 1.0]
        block = [float(n), ctx.L, *P, *(ctx.base or _IDENTITY), *(ctx.tool or _IDENTITY),
                 *ctx.lo.tolist(), *ctx.hi.tolist(), *ctx.cs]
        self.block = np.array(block, dtype=float)
        self.block.flags.writeable = False
        self._block = self.block.ctypes.data
        self._scratch = _Scratch(n)

    def attempt(self, q: list, Tt: np.ndarray, task: str, tol_p: float, tol_a: float,
                max_iterations: int) -> tuple:
        """One attempt from ``q`` at the target ``Tt`` (4×4): ``(q, success,
        iterations, position, angle, E)``, as :func:`reconkin.ik.solver._attempt_one`."""
        s = self._scratch
        s.q[:] = q
        s.T[:] = Tt.ravel()
        qa, Ta, oa = s.addr
        self.lib.rk_attempts(self._block, 1, Ta, qa, oa, TASK_CODES[task],
                             max_iterations, tol_p, tol_a)
        ok, it, pos, ang, E = s.out.tolist()
        return s.q.tolist(), ok == 1.0, int(it), pos, ang, E

    def attempts(self, Tt: np.ndarray, Q: np.ndarray, task: str, tol_p: float,
                 tol_a: float, max_iterations: int) -> tuple:
        """One attempt per row: targets ``Tt`` (N, 4, 4), starts ``Q`` (N, n); returns
        q, success, iterations, position, angle and E arrays."""
        Tt = np.ascontiguousarray(Tt, dtype=float)
        q = np.array(Q, dtype=float, order="C", copy=True)
        N = len(q)
        out = np.empty((N, 5))
        self.lib.rk_attempts(self._block, N, Tt.ctypes.data, q.ctypes.data,
                             out.ctypes.data, TASK_CODES[task], max_iterations, tol_p,
                             tol_a)
        return (q, out[:, 0] == 1.0, out[:, 1].astype(int), out[:, 2].copy(),
                out[:, 3].copy(), out[:, 4].copy())

    def restarts(self, starts: np.ndarray, Tt: np.ndarray, task: str, tol_p: float,
                 tol_a: float, max_iterations: int) -> tuple:
        """Attempts at ``Tt`` from the rows of ``starts`` (K, n) in order until one
        succeeds: ``(q, success, iterations, position, angle, E, attempts)`` of the
        successful attempt, else of the one of least E (the first of equals)."""
        S = np.ascontiguousarray(starts, dtype=float)
        T = np.ascontiguousarray(Tt, dtype=float)
        q = np.empty(self.n)
        out = np.empty(6)
        self.lib.rk_restarts(self._block, T.ctypes.data, len(S), S.ctypes.data,
                             q.ctypes.data, out.ctypes.data, TASK_CODES[task],
                             max_iterations, tol_p, tol_a)
        ok, it, pos, ang, E, used = out.tolist()
        return q, ok == 1.0, int(it), pos, ang, E, int(used)

    def pose_jacobian(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Tool poses ``(N, 4, 4)`` in the world and world-frame Jacobians of the tool
        point ``(N, 6, n)`` at ``Q`` (N, n)."""
        Q = np.ascontiguousarray(Q, dtype=float)
        N = len(Q)
        T34 = np.empty((N, 3, 4))
        Jc = np.empty((N, self.n, 6))
        self.lib.rk_pose_jacobian(self._block, N, Q.ctypes.data, T34.ctypes.data,
                                  Jc.ctypes.data)
        T = np.zeros((N, 4, 4))
        T[:, :3] = T34
        T[:, 3, 3] = 1.0
        return T, np.swapaxes(Jc, 1, 2)
