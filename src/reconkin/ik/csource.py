"""The C source of the compiled solver of :mod:`reconkin.ik.compiled`, generated.

* the kinematics (eq. 1 link transforms, the chain, the tool frame, the vector-method
  columns of eq. 14–17/19 at the tool point) are generated from
  :mod:`reconkin.kinematics` itself, run over the algebra of C expressions of
  :mod:`reconkin.native.cemit`: every operation the generic equations perform becomes one
  line of C. There is no second, hand-written copy of the equations;
* the task error rows and Jacobian rows likewise, from each task's
  :class:`reconkin.tasks.Task` (its ``error`` and ``jacobian``, with the rotation
  log of :mod:`reconkin.frames`), one function per task, chosen by the task code;
* the damping after each step (gain ratio, Nielsen's update, the stall count) from
  :func:`reconkin.ik.iteration.damping`, which the Python iteration runs over arrays;
* the rest of the iteration (the normal equations, the active set at the limits, the
  stopping rules) is the C of :data:`_LM_SOURCE`, the rules of
  :func:`reconkin.ik.iteration.attempts` on one row. The tests run both on the same targets and compare the results.

The damped normal equations are solved by Cholesky (the Python iteration uses
NumPy's LU): the two agree to rounding, so their iterates agree to rounding until a
decision (accept or reject a step) falls within rounding of its threshold.

Nothing from a machine file reaches the C source: the source depends on n and the
registered tasks alone.
"""

from __future__ import annotations

from typing import Sequence

from ..native.cemit import Lines
from ..kinematics import chain, compose, position_of, rotation_of, vector_columns
from ..tasks import REGISTRY, Task
from .iteration import damping, scaled_error

__all__ = ["source"]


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

#: The C of the iteration; ``rk_kin``, ``NJ`` and the task functions come before it.
#: Constants and rules as in reconkin.ik.iteration.
_LM_SOURCE = r"""
#define MU0 %(mu0)r
#define BIAS %(bias)r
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

/* error, E and residuals at R, p: the task's error rows, the lengths divided by L */
static int scaled_error(const machine_t *M, int task, const double *R, const double *p,
                        const double *T, double *e, double *E, double *pos, double *ang)
{
    double r[3];
    errors(task, R, p, T, M->L, e, r);
    *E = r[0]; *pos = r[1]; *ang = r[2];
    return ROWS[task];
}

/* the scaled task Jacobian, transposed (NJ x rows): the task's rows of each column,
   the lengths times cs / L, the angles times cs */
static void scaled_columns(const machine_t *M, int task, const double *R, const double *J,
                           double *Jt)
{
    columns(task, R, J, M->cs, M->L, Jt);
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
   position and angle residuals, E.  reconkin.ik.iteration.attempts, step by step. */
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
    double mu = MU0, nu = 2.0, E_ref = E, flat = 0.0;
    int touching = 0;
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
        double pred = 0.0, next[3];
        for (int j = 0; j < NJ; j++) pred += h[j] * (lam * h[j] + gl[j]);
        damping(E, En, pred, mu, nu, flat, next);
        mu = next[0]; nu = next[1]; flat = next[2];
        if (En < E) {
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
        }
        if (flat >= STALL_STEPS || mu >= MU_MAX) goto fail;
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


def source(n: int, tasks: Sequence[Task] | None = None) -> str:
    """The whole C source of the solver for ``n`` joints and ``tasks`` (default: those
    of :data:`reconkin.tasks.REGISTRY`; task code k is the k-th)."""
    from . import constants as s
    lm = _LM_SOURCE % {"mu0": s._MU0, "bias": s._BIAS, "mu_max": s._MU_MAX, "stall": s._STALL_STEPS,
                       "window": s._WINDOW, "active": int(s._ACTIVE_SET)}
    tasks = tuple(REGISTRY.values()) if tasks is None else tuple(tasks)
    return "\n".join(["/* reconkin: the compiled inverse-kinematics solver, "
                      f"{n} joints (generated) */",
                      "#include <math.h>", f"#define NJ {n}", "",
                      _kinematics_source(n), _tasks_source(tasks), _damping_source(),
                      lm])


def _damping_source() -> str:
    """C of ``damping``: :func:`reconkin.ik.iteration.damping` over C expressions;
    ``out``: μ, ν, flat."""
    out = Lines("d")
    result = damping(out.algebra, *(out.name(x) for x in ("E", "En", "pred", "mu", "nu",
                                                            "flat")))
    return "\n".join([
        "/* the damping after a step: reconkin.ik.iteration.damping (generated) */",
        "static void damping(double E, double En, double pred, double mu, double nu,",
        "                    double flat, double *out)",
        "{", *out.lines, *(f"    out[{k}] = {out.lift(x).code};" for k, x in enumerate(result)),
        "}", ""])


# --- generated task rows and errors ---------------------------------------------------

def _tasks_source(tasks: Sequence[Task]) -> str:
    """C of ``errors`` and ``columns`` (by task code) and the table ``ROWS``: each
    task's scaled error and Jacobian rows, generated from its
    :class:`~reconkin.tasks.Task` over C expressions."""
    parts = []
    for k, task in enumerate(tasks):
        parts += _task_functions(k, task)
    cases_e = [f"    case {k}: error_{k}(R, p, T, L, e, r); break;" for k in range(len(tasks))]
    cases_j = [f"    case {k}: columns_{k}(R, J, cs, L, Jt); break;" for k in range(len(tasks))]
    return "\n".join([
        *parts,
        f"static const int ROWS[] = {{{', '.join(str(t.size) for t in tasks)}}};",
        "",
        "/* the task error rows (ROWS[task]) from the pose R, p to the target T (4x4), the",
        "   lengths divided by L; r: E and the position and angle residuals */",
        "static void errors(int task, const double *R, const double *p, const double *T,",
        "                   double L, double *e, double *r)",
        "{", "    switch (task) {", *cases_e, "    }", "}", "",
        "/* the scaled task rows of the world-frame Jacobian columns J (NJ x 6: v, w) at",
        "   the tool rotation R, transposed (Jt: NJ x 6, the first ROWS[task] used) */",
        "static void columns(int task, const double *R, const double *J, const double *cs,",
        "                    double L, double *Jt)",
        "{", "    switch (task) {", *cases_j, "    }", "}", ""])


def _task_functions(k: int, task: Task) -> list[str]:
    """C of ``error_k`` and ``columns_k`` of one task (code k): its error rows and
    Jacobian rows over C expressions, with the scaling of
    :func:`reconkin.ik.iteration.evaluator` (lengths / L; E, the residuals)."""
    out = Lines("e")
    R = tuple(out.name(f"R[{i}]") for i in range(9))
    p = tuple(out.name(f"p[{i}]") for i in range(3))
    Rt = tuple(out.name(f"T[{4 * i + j}]") for i in range(3) for j in range(3))
    pt = tuple(out.name(f"T[{4 * i + 3}]") for i in range(3))
    e = task.error(out.algebra, R, p, Rt, pt)
    scaled, *r = scaled_error(out.algebra, e, task.lengths, out.name("L"))
    error = [f"/* task {task.name!r}: its error rows, the lengths / L; r: E, residuals */",
             f"static void error_{k}(const double *R, const double *p, const double *T, "
             f"double L, double *e, double *r)", "{", *out.lines,
             *(f"    e[{i}] = {out.lift(x).code};" for i, x in enumerate(scaled)),
             *(f"    r[{i}] = {out.lift(x).code};" for i, x in enumerate(r)), "}", ""]
    out = Lines("j")
    R = tuple(out.name(f"R[{i}]") for i in range(9))
    c = tuple(out.name(f"c[{i}]") for i in range(6))
    length, angle = out.name("k"), out.name("s")        # the scales of the rows
    rows = [x * (length if r < task.lengths else angle)
            for r, x in enumerate(task.jacobian(R, c[:3], c[3:]))]
    jac = [f"/* task {task.name!r}: its rows of the Jacobian columns, scaled */",
           f"static void columns_{k}(const double *R, const double *J, const double *cs, "
           f"double L, double *Jt)", "{", "    (void)R;",
           "    for (int j = 0; j < NJ; j++) {",
           "        const double *c = J + 6 * j, s = cs[j], k = s / L;",
           "        double *o = Jt + 6 * j;",
           *("    " + x for x in out.lines),
           *(f"        o[{r}] = {out.lift(x).code};" for r, x in enumerate(rows)),
           "    }", "}", ""]
    return error + jac
