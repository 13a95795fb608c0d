"""The C text of a machine's compiled library (no SymPy), made from :mod:`reconkin.kinematics`.

One library per DH table holds every kernel of the machine: the pose ``^0T_n`` (the
product of eq. 1, Filiposka, Djuric, ElMaraghy 2014) and the geometric Jacobian of
the origin of frame n by either method (eq. 14–17 or 8–11) in either frame (eq. 21).
The C is written by running the generic equations over the algebra of C expressions
of :mod:`reconkin.native.cemit`, with the table's numbers folded in (a zero twist term
vanishes, a unit one disappears): the same operations in the same order as the
reference. Around the kernels: the batch driver (sines and cosines of
:data:`BLOCK_ROWS` rows at once, streaming stores) and the CPython extension of the
single calls and the one-pose measures. :mod:`reconkin.native` compiles and loads it.

Nothing from a machine file but its numbers (written with ``repr``) reaches the C.
"""

from __future__ import annotations

import hashlib

from .cemit import Lines, operation_count
from ..joint_types import link_parameters
from ..kinematics import chain, jacobian_columns
from ..model import MachineModel as Machine

__all__ = ["KERNELS", "BLOCK_ROWS", "source"]

#: The kernels of a library: name -> (kind, method, frame).
KERNELS = {"fk": ("fkine", None, None),
           "jvb": ("jacobian", "vector", "base"),
           "jve": ("jacobian", "vector", "end-effector"),
           "jnb": ("jacobian", "newton-euler", "base"),
           "jne": ("jacobian", "newton-euler", "end-effector")}


def _links(machine: Machine, out: Lines, precomputed: bool = False) -> list:
    """The links (C, S, d, a, Ks, Kc) of eq. 1 as C expressions of ``q[i]``: the joint
    variable added as the joint's type says, as :func:`reconkin.transforms.numeric_links`.
    ``precomputed``: the cosine and sine of a rotational joint's angle are read from
    ``cs[i*RB]`` and ``sn[i*RB]`` (a batch computes them for a block of rows at once)."""
    links = []
    for i, (joint, (rot, th, d, a, ca, sa)) in enumerate(zip(machine.joints, machine.dh)):
        q = out.name(f"q[{i}]")
        if rot and precomputed:     # θ not needed (a zero angle records no operation)
            _, D = link_parameters(joint.kind, out.zero, out.const(d), q)
            C, S = out.name(f"cs[{i} * RB]"), out.name(f"sn[{i} * RB]")
        else:
            angle, D = link_parameters(joint.kind, out.const(th), out.const(d), q)
            C, S = out.call("cos", angle), out.call("sin", angle)
        links.append((C, S, D, out.const(a), out.const(sa), out.const(ca)))
    return links


def _kernel_body(machine: Machine, kind: str, method: str | None, frame: str | None,
                 name: str, precomputed: bool = False) -> tuple[str, dict]:
    """C of ``static void rk_<name>(const double *q, double *o)``, and its operation
    count; ``precomputed``: of ``rk_<name>_sc(q, cs, sn, o)``, which reads the joint
    angles' cosines and sines (see :func:`_links`)."""
    from ..transforms import joint_weights
    out = Lines()
    links = _links(machine, out, precomputed)
    n = machine.n
    if kind == "fkine":
        T = chain(links, out.algebra)[-1]
        outputs = [x.code for x in T] + ["0.0", "0.0", "0.0", "1.0"]
    else:
        columns, _ = jacobian_columns(links, joint_weights(machine), out.algebra, method,
                                      frame)
        outputs = [columns[j][r].code for r in range(6) for j in range(n)]
    head = (f"static inline void rk_{name}_sc(const double *q, const double *cs, "
            f"const double *sn, double *o)" if precomputed else
            f"static void rk_{name}(const double *q, double *o)")
    body = [head, "{", *out.lines]
    body += [f"    o[{k}] = {code};" for k, code in enumerate(outputs)]
    body.append("}")
    return "\n".join(body), operation_count(out)


#: Rows per block of a batch: the sines and cosines of a block's joint angles are
#: computed together, a loop the compiler vectorizes.
BLOCK_ROWS = 64

_BATCH_SUPPORT = r"""
#include <stdint.h>
#include <string.h>
#define RB %(rb)d
%(sincos)s
static const int RK_REVOLUTE[NJ] = {%(rot)s};
static const double RK_TH[NJ] = {%(th)s};

/* cosines and sines of the joint angles of rows Q[0..b) (b <= RB) into cs, sn (column j
   of joint j at j*RB): the polynomial of rk_sincos_fast for all, the C library where
   an angle is beyond its range */
static inline void rk_block_trig(long b, const double *Q, double *cs, double *sn)
{
    for (int j = 0; j < NJ; j++) {
        if (!RK_REVOLUTE[j]) continue;
        const double th = RK_TH[j];
        double *c = cs + j * RB, *s = sn + j * RB;
        for (long i = 0; i < b; i++) rk_sincos_fast(th + Q[NJ * i + j], s + i, c + i);
        for (long i = 0; i < b; i++) {
            const double x = th + Q[NJ * i + j];
            if (!(fabs(x) <= %(limit)r)) { s[i] = sin(x); c[i] = cos(x); }
        }
    }
}

/* rows of a block written out: into a reused output far larger than the caches, with
   streaming stores (they bypass the cache, so no line is read before it is written:
   half the memory traffic); otherwise, or where O is not 16-byte aligned, copied (a
   fresh output's pages are zeroed by the system as they are first written, and
   ordinary stores then find its lines in the cache) */
#if defined(__SSE2__)
#include <emmintrin.h>
#endif
static inline void rk_block_out(double *dst, const double *buf, long count, int stream)
{
#if defined(__SSE2__)
    if (stream && ((uintptr_t)dst & 15) == 0 && count %% 2 == 0) {
        for (long k = 0; k < count; k += 2) _mm_stream_pd(dst + k, _mm_load_pd(buf + k));
        return;
    }
#endif
    (void)stream;
    memcpy(dst, buf, 8 * (size_t)count);
}

/* A batch split across threads: share t of rows [t*step, (t+1)*step) on a thread of
   its own, share 0 on the calling thread, every thread joined before the call
   returns (so nothing is still writing when Python regains control, even after a
   Ctrl-C). A thread that cannot be started has its share run here. */
typedef void (*rk_batch_fn)(long, const double *, double *, int);
#define RK_MAX_THREADS 64
#if !defined(_WIN32)
#include <pthread.h>
typedef struct { rk_batch_fn f; long N; const double *Q; double *O; int stream; } rk_share;
static void *rk_share_run(void *p)
{
    rk_share *s = (rk_share *)p;
    s->f(s->N, s->Q, s->O, s->stream);
    return NULL;
}
#endif
static void rk_split(rk_batch_fn f, long N, const double *Q, double *O, long size,
                     int stream, int threads)
{
    if (threads > RK_MAX_THREADS) threads = RK_MAX_THREADS;
    if (threads < 2 || N < 2 * threads) { f(N, Q, O, stream); return; }
#if defined(_WIN32)
    f(N, Q, O, stream);
#else
    const long step = (N + threads - 1) / threads;
    pthread_t tid[RK_MAX_THREADS];
    rk_share sh[RK_MAX_THREADS];
    int started[RK_MAX_THREADS] = {0};
    for (int t = 1; t < threads && t * step < N; t++) {
        const long start = t * step, rows = N - start < step ? N - start : step;
        sh[t].f = f; sh[t].N = rows; sh[t].Q = Q + (long)NJ * start;
        sh[t].O = O + size * start; sh[t].stream = stream;
        started[t] = pthread_create(&tid[t], NULL, rk_share_run, &sh[t]) == 0;
        if (!started[t]) f(rows, sh[t].Q, sh[t].O, stream);
    }
    f(step, Q, O, stream);
    for (int t = 1; t < threads; t++) if (started[t]) pthread_join(tid[t], NULL);
#endif
}

/* the batches: one version for processors with AVX2 and one for any other, chosen
   when the library is loaded (GCC on x86-64 Linux; one version elsewhere) */
#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__)
#define RK_BATCH __attribute__((target_clones("avx2", "default")))
#else
#define RK_BATCH
#endif
"""

_ENTRY = r"""
RK_BATCH void rk_%(k)s_batch(long N, const double *Q, double *O, int stream_out)
{
    double cs[NJ * RB], sn[NJ * RB];
    double buf[%(size)d * RB] __attribute__((aligned(64)));
    const int stream = stream_out;      /* the caller's choice (NativeLibrary.evaluate) */
    for (long i0 = 0; i0 < N; i0 += RB) {
        const long b = N - i0 < RB ? N - i0 : RB;
        const double *Qb = Q + (long)NJ * i0;
        rk_block_trig(b, Qb, cs, sn);
        for (long i = 0; i < b; i++)
            rk_%(k)s_sc(Qb + NJ * i, cs + i, sn + i, buf + %(size)d * i);
        rk_block_out(O + %(size)d * i0, buf, %(size)d * b, stream);
    }
#if defined(__SSE2__)
    if (stream) _mm_sfence();              /* the streamed rows visible to every thread */
#endif
}

void rk_%(k)s_split(long N, const double *Q, double *O, int stream, int threads)
{
    rk_split(rk_%(k)s_batch, N, Q, O, %(size)d, stream, threads);
}

int rk_%(k)s_one(const double *q, double *o)
{
    for (int i = 0; i < %(n)d; i++) if (!isfinite(q[i])) return 1;
    rk_%(k)s(q, o);
    return 0;
}
"""

_PYTHON = r"""
#ifdef RK_PYTHON
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#define NPY_NO_DEPRECATED_API NPY_1_7_API_VERSION
#include <numpy/arrayobject.h>

/* q from a float64 C-contiguous ndarray of length NJ, or a list or tuple of NJ
   floats or ints (not bools); 0 when read and finite, else -1 (the caller then
   falls back to the checked Python path, which names what is wrong) */
static int read_q(PyObject *arg, double *q)
{
    if (PyArray_Check(arg)) {
        PyArrayObject *a = (PyArrayObject *)arg;
        if (PyArray_TYPE(a) != NPY_DOUBLE || PyArray_NDIM(a) != 1
            || PyArray_DIM(a, 0) != NJ || !PyArray_IS_C_CONTIGUOUS(a)) return -1;
        const double *d = (const double *)PyArray_DATA(a);
        for (int i = 0; i < NJ; i++) q[i] = d[i];
    } else if (PyList_CheckExact(arg) || PyTuple_CheckExact(arg)) {
        if (PySequence_Fast_GET_SIZE(arg) != NJ) return -1;
        PyObject **items = PySequence_Fast_ITEMS(arg);
        for (int i = 0; i < NJ; i++) {
            PyObject *x = items[i];
            if (PyFloat_Check(x)) q[i] = PyFloat_AS_DOUBLE(x);
            else if (PyLong_CheckExact(x)) {
                q[i] = PyLong_AsDouble(x);
                if (q[i] == -1.0 && PyErr_Occurred()) { PyErr_Clear(); return -1; }
            } else return -1;
        }
    } else return -1;
    for (int i = 0; i < NJ; i++) if (!isfinite(q[i])) return -1;
    return 0;
}

static PyObject *call(void (*f)(const double *, double *), int rows, int cols,
                      PyObject *const *args, Py_ssize_t nargs)
{
    double q[NJ];
    if (nargs != 1 || read_q(args[0], q)) Py_RETURN_NONE;
    npy_intp dims[2] = {rows, cols};
    PyObject *out = PyArray_SimpleNew(2, dims, NPY_DOUBLE);
    if (out == NULL) return NULL;
    f(q, (double *)PyArray_DATA((PyArrayObject *)out));
    return out;
}

%(wrappers)s

/* Yoshikawa's manipulability of the scaled Jacobian (reconkin.singularity.measures):
   J of the vector method (rk_jvb), its linear rows / L and its T columns * L, then
   |det| (n = 6) or sqrt(det) of the Gram matrix (J J^T for n > 6, J^T J for n < 6),
   by Gaussian elimination with partial pivoting. manip(q, L) -> float, or None. */
static const int RK_ROT[NJ] = {%(rot)s};

static double rk_det(double *A, int m)
{
    double det = 1.0;
    for (int c = 0; c < m; c++) {
        int p = c;
        for (int r = c + 1; r < m; r++) if (fabs(A[m * r + c]) > fabs(A[m * p + c])) p = r;
        if (A[m * p + c] == 0.0) return 0.0;
        if (p != c) {
            for (int k = 0; k < m; k++) {
                double t = A[m * c + k]; A[m * c + k] = A[m * p + k]; A[m * p + k] = t;
            }
            det = -det;
        }
        double d = A[m * c + c];
        det *= d;
        for (int r = c + 1; r < m; r++) {
            double f = A[m * r + c] / d;
            for (int k = c; k < m; k++) A[m * r + k] -= f * A[m * c + k];
        }
    }
    return det;
}

/* The scaled Jacobian at q into J; 1 when q or L cannot be read (the checked path
   answers then). */
static int rk_scaled(PyObject *const *args, double *J)
{
    double q[NJ];
    if (read_q(args[0], q) || !PyFloat_CheckExact(args[1])) return 1;
    double L = PyFloat_AS_DOUBLE(args[1]);
    if (!(L > 0) || !isfinite(L)) return 1;
    rk_jvb(q, J);
    for (int r = 0; r < 6; r++)
        for (int j = 0; j < NJ; j++) {
            double x = J[NJ * r + j];
            if (r < 3) x /= L;
            if (!RK_ROT[j]) x *= L;
            J[NJ * r + j] = x;
        }
    return 0;
}

static PyObject *py_manip(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double J[6 * NJ];
    if (nargs != 2 || rk_scaled(args, J)) Py_RETURN_NONE;
    double w;
    if (NJ == 6) {
        w = fabs(rk_det(J, 6));
    } else {
        int m = NJ > 6 ? 6 : NJ;
        double G[36 > NJ * NJ ? 36 : NJ * NJ];
        for (int a = 0; a < m; a++)
            for (int b = 0; b < m; b++) {
                double g = 0.0;
                if (NJ > 6) for (int k = 0; k < NJ; k++) g += J[NJ * a + k] * J[NJ * b + k];
                else for (int k = 0; k < 6; k++) g += J[NJ * k + a] * J[NJ * k + b];
                G[m * a + b] = g;
            }
        double d = rk_det(G, m);
        w = d > 0 ? sqrt(d) : 0.0;
    }
    return PyFloat_FromDouble(w);
}

/* The condition number sigma_max / sigma_min of the scaled Jacobian
   (reconkin.singularity.measures), inf when sigma_min <= rtol * sigma_max. The
   singular values by one-sided Jacobi rotations (Hestenes) of the columns of J
   (n <= 6) or of J^T (n > 6), swept until every pair is orthogonal to rounding;
   they come with high relative accuracy. cond(q, L, rtol) -> float, or None. */
static PyObject *py_cond(PyObject *self, PyObject *const *args, Py_ssize_t nargs)
{
    double J[6 * NJ], A[6 * NJ];
    if (nargs != 3 || !PyFloat_CheckExact(args[2]) || rk_scaled(args, J)) Py_RETURN_NONE;
    double rtol = PyFloat_AS_DOUBLE(args[2]);
    if (!(rtol >= 0) || !isfinite(rtol)) Py_RETURN_NONE;
    /* A: k columns of length m, column c at A[m * c] */
    const int k = NJ <= 6 ? NJ : 6, m = NJ <= 6 ? 6 : NJ;
    for (int c = 0; c < k; c++)
        for (int i = 0; i < m; i++)
            A[m * c + i] = NJ <= 6 ? J[NJ * i + c] : J[NJ * c + i];
    double nrm[6];
    for (int sweep = 0; sweep < 60; sweep++) {
        int rotated = 0;
        for (int c = 0; c < k; c++) {      /* squared column norms, kept up to date */
            double s2 = 0.0;
            for (int i = 0; i < m; i++) s2 += A[m * c + i] * A[m * c + i];
            nrm[c] = s2;
        }
        for (int p = 0; p < k - 1; p++)
            for (int r = p + 1; r < k; r++) {
                double *x = A + m * p, *y = A + m * r, g = 0.0;
                for (int i = 0; i < m; i++) g += x[i] * y[i];
                if (g == 0.0 || fabs(g) <= 1e-15 * sqrt(nrm[p] * nrm[r])) continue;
                rotated = 1;
                double zeta = (nrm[r] - nrm[p]) / (2.0 * g), az = fabs(zeta);
                double t = 1.0 / (az + (az < 1e150 ? sqrt(1.0 + az * az) : az));
                if (zeta < 0) t = -t;
                double cs = 1.0 / sqrt(1.0 + t * t), sn = cs * t;
                for (int i = 0; i < m; i++) {
                    double u = x[i], v = y[i];
                    x[i] = cs * u - sn * v;
                    y[i] = sn * u + cs * v;
                }
                nrm[p] -= t * g;
                nrm[r] += t * g;
            }
        if (!rotated) break;
    }
    double smax = 0.0, smin = INFINITY;
    for (int c = 0; c < k; c++) {
        double s2 = 0.0;
        for (int i = 0; i < m; i++) s2 += A[m * c + i] * A[m * c + i];
        double sv = sqrt(s2);
        if (sv > smax) smax = sv;
        if (sv < smin) smin = sv;
    }
    return PyFloat_FromDouble(smin > rtol * smax ? smax / smin : INFINITY);
}

static PyMethodDef rk_methods[] = {
    {"manip", (PyCFunction)(void (*)(void))py_manip, METH_FASTCALL, NULL},
    {"cond", (PyCFunction)(void (*)(void))py_cond, METH_FASTCALL, NULL},
%(table)s
    {NULL, NULL, 0, NULL}
};

static struct PyModuleDef rk_module = {PyModuleDef_HEAD_INIT, "%(module)s", NULL, -1,
                                       rk_methods};

PyMODINIT_FUNC PyInit_%(module)s(void)
{
    import_array();
    return PyModule_Create(&rk_module);
}
#endif
"""


def source(machine: Machine) -> tuple[str, str, dict]:
    """``(C source, module name, operation counts per kernel)`` of the machine's
    library; the module name is a hash of the kernels, so that libraries of
    different tables never share a name."""
    n = machine.n
    from ..codegen.sincos import TRIG_FAST_LIMIT, c_sincos_source
    bodies, counts, entries = [], {}, []
    for name, (kind, method, frame) in KERNELS.items():
        body, count = _kernel_body(machine, kind, method, frame, name)
        batch_body, _ = _kernel_body(machine, kind, method, frame, name, precomputed=True)
        bodies += [body, batch_body]
        counts[name] = count
        size = 16 if kind == "fkine" else 6 * n
        entries.append(_ENTRY % {"k": name, "n": n, "size": size})
    support = _BATCH_SUPPORT % {
        "rb": BLOCK_ROWS, "sincos": c_sincos_source(), "limit": TRIG_FAST_LIMIT,
        "rot": ", ".join("1" if row.rot else "0" for row in machine.dh),
        "th": ", ".join(repr(float(row[1])) for row in machine.dh)}
    kernels = "\n\n".join(["#include <math.h>", f"#define NJ {n}", support, *bodies,
                            *entries])
    module = "rk_" + hashlib.sha256(kernels.encode()).hexdigest()[:20]
    wrappers = "\n".join(
        f"static PyObject *py_{k}(PyObject *self, PyObject *const *args, "
        f"Py_ssize_t nargs)\n{{ return call(rk_{k}, {4 if kind == 'fkine' else 6}, "
        f"{4 if kind == 'fkine' else n}, args, nargs); }}"
        for k, (kind, _, _) in KERNELS.items())
    table = "\n".join(f'    {{"{k}", (PyCFunction)(void (*)(void))py_{k}, METH_FASTCALL, '
                      f'NULL}},' for k in KERNELS)
    rot = ", ".join("1" if row.rot else "0" for row in machine.dh)
    python = _PYTHON % {"wrappers": wrappers, "table": table, "module": module, "rot": rot}
    header = ("/* reconkin: the compiled kernels of one DH table (generated from "
              "reconkin.kinematics) */\n")
    return header + kernels + "\n" + python, module, counts
