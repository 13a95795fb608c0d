"""The C of the closed-form inverse kinematics (:mod:`reconkin.ik.closed_form`).

One source serves every machine: the shape of the solve (arm, position, five-axis),
the elimination's case, the degree of joint 3's equation, the DH rows, the base and
tool frames and the five-axis constants are run-time inputs (the *block*, packed by
:func:`reconkin.ik.closed_compiled.block`), so nothing is generated per machine and
nothing from a machine file reaches the source.

The C follows the NumPy solve step for step — the same equations in the same order:
the point w(q₃), the two equations and their elimination (``residual``), the roots
of joint 3's equation (degree 1: ``A cos θ + B sin θ = C``; degree 2: the roots of
z²·f(z) on the unit circle; a length of degree ≤ 2 by formula, higher by
Durand–Kerner; each polished by Newton's method), the back-substitution of joints 2
and 1, Paden–Kahan subproblem 2 for the wrist or the five-axis rotary pair, the
wrist's last joint, and the five-axis linear solve.
"""

from __future__ import annotations

from .closed_cposition import POSITION

__all__ = ["SOURCE", "BLOCK", "SLOTS"]

#: Offsets into the block of doubles (see :func:`reconkin.ik.closed_compiled.block`).
BLOCK = {"kind": 0, "case": 1, "sub": 2, "degree": 3, "L": 4, "lo": 5, "hi": 6, "n": 7,
         "c3": 8, "rows": 11, "base": 47, "base_inv": 59, "tool_inv": 71, "tool": 83,
         "a": 95, "b": 96, "P0": 97, "P1": 106, "u": 115, "size": 118}
#: Candidates a target (arm: 4 roots × 2 branches × 2 wrists; position: 4 × 2;
#: five-axis: 2).
SLOTS = {0: 16, 1: 8, 2: 2}

SOURCE = r"""
#include <math.h>
#include <complex.h>
#include <string.h>

#define ROOT_TOL 1e-6
#define SQRT_TOL 1e-9
#define CS_TOL 1e-9
#define PI 3.14159265358979323846

typedef struct { int rot; double th, d, a, ca, sa; } Row;
typedef struct { double p[3], K, px, py, pz; } Pose;
typedef struct {
    int kind, cas, sub, degree, n; double L, lo, hi, c3[3]; Row r[6];
    const double *base, *base_inv, *tool_inv, *tool;
    int a, b; const double *P0, *P1, *u;
} Blk;

static void unpack(const double *k, Blk *B) {
    B->kind = (int)k[0]; B->cas = (int)k[1]; B->sub = (int)k[2]; B->degree = (int)k[3];
    B->L = k[4]; B->lo = k[5]; B->hi = k[6]; B->n = (int)k[7];
    for (int i = 0; i < 3; i++) B->c3[i] = k[8 + i];
    for (int i = 0; i < 6; i++) {
        const double *r = k + 11 + 6 * i;
        B->r[i].rot = r[0] != 0.0; B->r[i].th = r[1]; B->r[i].d = r[2];
        B->r[i].a = r[3]; B->r[i].ca = r[4]; B->r[i].sa = r[5];
    }
    B->base = k + 47; B->base_inv = k + 59; B->tool_inv = k + 71; B->tool = k + 83;
    B->a = (int)k[95]; B->b = (int)k[96]; B->P0 = k + 97; B->P1 = k + 106; B->u = k + 115;
}

/* X (3x4, row-major) times Y (3x4) as 4x4 with a last row 0 0 0 1 */
static void mul34(const double *X, const double *Y, double *Z) {
    for (int i = 0; i < 3; i++) {
        for (int j = 0; j < 4; j++) {
            double s = X[4 * i] * Y[j] + X[4 * i + 1] * Y[4 + j] + X[4 * i + 2] * Y[8 + j];
            Z[4 * i + j] = s + (j == 3 ? X[4 * i + 3] : 0.0);
        }
    }
}

/* A cos t + B sin t = C: t[2], ok[2]; returns 1 when t is free (A = B = C = 0) */
static int cos_sin(double A, double B, double C, double scale, double *t, int *ok) {
    double r = hypot(A, B);
    ok[0] = ok[1] = 0; t[0] = t[1] = 0.0;
    if (r <= CS_TOL * scale) {
        if (fabs(C) <= CS_TOL * scale) { ok[0] = 1; return 1; }
        return 0;
    }
    double x = C / r;
    if (fabs(x) > 1 + CS_TOL) return 0;
    if (x > 1) x = 1; if (x < -1) x = -1;
    double h = acos(x), phi = atan2(B, A);
    t[0] = phi + h; t[1] = phi - h; ok[0] = ok[1] = 1;
    return 0;
}

/* P1^T Rz(-ta) v = Rz(tb) u: ta[2], tb[2], ok[2]; returns free (ta = sample) */
static int two_rotations(const double *P1, const double *v, const double *u,
                         double sample, double *ta, double *tb, int *ok) {
    double e0 = P1[2], e1 = P1[5], e2 = P1[8];
    double A = e0 * v[0] + e1 * v[1], B = e0 * v[1] - e1 * v[0], C = u[2] - e2 * v[2];
    int fr = cos_sin(A, B, C, 1.0, ta, ok);
    if (fr) ta[0] = ta[1] = sample;
    for (int k = 0; k < 2; k++) {
        double c = cos(ta[k]), s = sin(ta[k]);
        double x[3] = {c * v[0] + s * v[1], c * v[1] - s * v[0], v[2]};
        double m0 = P1[0] * x[0] + P1[3] * x[1] + P1[6] * x[2];
        double m1 = P1[1] * x[0] + P1[4] * x[1] + P1[7] * x[2];
        tb[k] = atan2(m1, m0) - atan2(u[1], u[0]);
    }
    return fr;
}

""" + POSITION + r"""
/* --- the wrist ---------------------------------------------------------------- */
static int wrist(const Blk *B, const double *q, const double *T06, double sample,
                 double (*W)[3], int *ok) {
    double x[3] = {1, 0, 0}, y[3] = {0, 1, 0}, z[3] = {0, 0, 1};     /* columns of R03 */
    for (int k = 0; k < 3; k++) {
        const Row *r = &B->r[k];
        double th = r->rot ? r->th + q[k] : r->th, c = cos(th), s = sin(th);
        for (int i = 0; i < 3; i++) {
            double xi = c * x[i] + s * y[i], yi = c * y[i] - s * x[i];
            x[i] = xi; y[i] = yi;
        }
        for (int i = 0; i < 3; i++) {
            double yi = r->ca * y[i] + r->sa * z[i], zi = r->ca * z[i] - r->sa * y[i];
            y[i] = yi; z[i] = zi;
        }
    }
    const Row *r4 = &B->r[3], *r5 = &B->r[4], *r6 = &B->r[5];
    double c0[3], c2[3], m0[3], m2[3];
    for (int i = 0; i < 3; i++) {
        c0[i] = T06[4 * i];
        c2[i] = T06[4 * i + 1] * r6->sa + T06[4 * i + 2] * r6->ca;
    }
    double *cols[3] = {x, y, z};
    for (int j = 0; j < 3; j++) {
        m0[j] = cols[j][0] * c0[0] + cols[j][1] * c0[1] + cols[j][2] * c0[2];
        m2[j] = cols[j][0] * c2[0] + cols[j][1] * c2[1] + cols[j][2] * c2[2];
    }
    double P1[9] = {1, 0, 0, 0, r4->ca, -r4->sa, 0, r4->sa, r4->ca};
    double u[3] = {0, -r5->sa, r5->ca}, t4[2], t5[2];
    int fr = two_rotations(P1, m2, u, sample + r4->th, t4, t5, ok);
    double ca4 = r4->ca, sa4 = r4->sa, ca5 = r5->ca, sa5 = r5->sa;
    for (int k = 0; k < 2; k++) {
        double c4 = cos(t4[k]), s4 = sin(t4[k]), c5 = cos(t5[k]), s5 = sin(t5[k]);
        double ax[3] = {c5, ca4 * s5, sa4 * s5};
        double ay[3] = {-s5 * ca5, ca4 * c5 * ca5 - sa4 * sa5, sa4 * c5 * ca5 + ca4 * sa5};
        double a0 = (c4 * ax[0] - s4 * ax[1]) * m0[0] + (s4 * ax[0] + c4 * ax[1]) * m0[1] + ax[2] * m0[2];
        double a1 = (c4 * ay[0] - s4 * ay[1]) * m0[0] + (s4 * ay[0] + c4 * ay[1]) * m0[1] + ay[2] * m0[2];
        W[k][0] = t4[k] - r4->th; W[k][1] = t5[k] - r5->th; W[k][2] = atan2(a1, a0) - r6->th;
    }
    return fr;
}

/* --- five-axis ----------------------------------------------------------------- */
static void link(const Row *r, double q, double *A) {   /* eq. 1 as 3x4 */
    double th = r->rot ? r->th + q : r->th, d = r->rot ? r->d : r->d + q;
    double c = cos(th), s = sin(th);
    double M[12] = {c, -s * r->ca, s * r->sa, r->a * c,
                    s, c * r->ca, -c * r->sa, r->a * s,
                    0, r->sa, r->ca, d};
    memcpy(A, M, sizeof M);
}

static int five_axis(const Blk *B, const double *T, const double *hint, double *Q, int *ok) {
    int n = B->n, a = B->a, b = B->b;
    double v[3], ta[2], tb[2];
    for (int j = 0; j < 3; j++)
        v[j] = B->P0[j] * T[2] + B->P0[3 + j] * T[6] + B->P0[6 + j] * T[10];
    double sample = (hint ? hint[a] : 0.0) + B->r[a].th;
    int fr = two_rotations(B->P1, v, B->u, sample, ta, tb, ok);
    for (int k = 0; k < 2; k++) {
        double *q = Q + k * n;
        for (int j = 0; j < n; j++) q[j] = 0.0;
        q[a] = ta[k] - B->r[a].th; q[b] = tb[k] - B->r[b].th;
        double F[12], G[12], axes[3][3]; int m = 0;
        memcpy(F, B->base, sizeof F);
        for (int j = 0; j < n; j++) {
            if (j != a && j != b && m < 3) {
                for (int i = 0; i < 3; i++) axes[m][i] = F[4 * i + 2];
                m++;
            }
            double A[12]; link(&B->r[j], q[j], A);
            mul34(F, A, G); memcpy(F, G, sizeof F);
        }
        mul34(F, B->tool, G);
        double rhs[3] = {T[3] - G[3], T[7] - G[7], T[11] - G[11]};
        double *c0 = axes[0], *c1 = axes[1], *c2 = axes[2];
        double det = c0[0] * (c1[1] * c2[2] - c1[2] * c2[1]) - c1[0] * (c0[1] * c2[2] - c0[2] * c2[1])
                   + c2[0] * (c0[1] * c1[2] - c0[2] * c1[1]);
        if (fabs(det) <= 1e-12) { ok[k] = 0; continue; }
        double d[3];
        for (int col = 0; col < 3; col++) {
            double C[3][3];
            for (int i = 0; i < 3; i++) for (int j2 = 0; j2 < 3; j2++)
                C[j2][i] = (j2 == col ? rhs[i] : axes[j2][i]);
            d[col] = (C[0][0] * (C[1][1] * C[2][2] - C[1][2] * C[2][1])
                      - C[1][0] * (C[0][1] * C[2][2] - C[0][2] * C[2][1])
                      + C[2][0] * (C[0][1] * C[1][2] - C[0][2] * C[1][1])) / det;
        }
        for (int j = 0, m2 = 0; j < n; j++) if (j != a && j != b) q[j] = d[m2++];
    }
    return fr;
}

/* the residual of q at the target T (4x4 world): position, and the angle of the
   task (arm: the rotation between the poses; five-axis: between the tool axes) */
static void residual_of(const Blk *B, const double *q, const double *T, double *res) {
    double F[12], G[12], A[12];
    memcpy(F, B->base, sizeof F);
    for (int j = 0; j < B->n; j++) { link(&B->r[j], q[j], A); mul34(F, A, G); memcpy(F, G, sizeof F); }
    mul34(F, B->tool, G);
    double dx = G[3] - T[3], dy = G[7] - T[7], dz = G[11] - T[11];
    res[0] = sqrt(dx * dx + dy * dy + dz * dz);
    res[1] = 0.0;
    if (B->kind == 0) {                       /* R*^T R: its angle from sin and cos */
        double M[9];
        for (int i = 0; i < 3; i++) for (int j = 0; j < 3; j++)
            M[3 * i + j] = T[i] * G[j] + T[4 + i] * G[4 + j] + T[8 + i] * G[8 + j];
        double s1 = M[7] - M[5], s2 = M[2] - M[6], s3 = M[3] - M[1];
        res[1] = atan2(0.5 * sqrt(s1 * s1 + s2 * s2 + s3 * s3), 0.5 * (M[0] + M[4] + M[8] - 1));
    } else if (B->kind == 2) {                /* between the z axes */
        double a[3] = {G[2], G[6], G[10]}, b[3] = {T[2], T[6], T[10]};
        double cx = a[1] * b[2] - a[2] * b[1], cy = a[2] * b[0] - a[0] * b[2];
        double cz = a[0] * b[1] - a[1] * b[0];
        res[1] = atan2(sqrt(cx * cx + cy * cy + cz * cz), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]);
    }
}

static void residuals(const Blk *B, const double *Tt, const double *Qt, const unsigned char *okt,
                      int S, double *res) {
    for (int s = 0; s < S; s++) {
        if (okt[s]) residual_of(B, Qt + B->n * s, Tt, res + 2 * s);
        else res[2 * s] = res[2 * s + 1] = INFINITY;
    }
}

/* N targets T (N x 16, world): candidates Q (N x SLOTS x n), ok (N x SLOTS), free (N),
   and the residual of each candidate (N x SLOTS x 2: position, angle) */
void rk_closed(const double *blk, long N, const double *T, const double *hint,
               double *Q, unsigned char *ok, unsigned char *free_out, double *res) {
    Blk B; unpack(blk, &B);
    int n = B.n, S = B.kind == 0 ? 16 : (B.kind == 1 ? 8 : 2);
    for (long t = 0; t < N; t++) {
        const double *Tt = T + 16 * t, *h = hint ? hint + n * t : 0;
        double *Qt = Q + (long)S * n * t; unsigned char *okt = ok + (long)S * t;
        int oks[16]; double T06[12];
        if (B.kind == 2) {
            free_out[t] = (unsigned char)five_axis(&B, Tt, h, Qt, oks);
            for (int s = 0; s < 2; s++) okt[s] = (unsigned char)oks[s];
            residuals(&B, Tt, Qt, okt, 2, res + 4 * t);
            continue;
        }
        double W[12]; for (int i = 0; i < 12; i++) W[i] = Tt[i];
        mul34(B.base_inv, W, T06);
        double p[3];
        if (B.kind == 1) {
            for (int i = 0; i < 3; i++) p[i] = T06[4 * i + 3];
        } else {
            double X[12]; mul34(T06, B.tool_inv, X); memcpy(T06, X, sizeof X);
            const Row *r6 = &B.r[5];
            double o[3] = {r6->a, r6->sa * r6->d, r6->ca * r6->d};
            for (int i = 0; i < 3; i++)
                p[i] = T06[4 * i + 3] - (T06[4 * i] * o[0] + T06[4 * i + 1] * o[1] + T06[4 * i + 2] * o[2]);
        }
        double sample3 = h ? h[2] : (B.r[2].rot ? 0.0 : (B.lo + B.hi) / 2);
        double P3[8][3]; int ok3[8];
        int fr = position(&B, p, sample3, P3, ok3);
        if (B.kind == 1) {
            for (int s = 0; s < 8; s++) {
                for (int j = 0; j < 3; j++) Qt[3 * s + j] = P3[s][j];
                okt[s] = (unsigned char)ok3[s];
            }
            free_out[t] = (unsigned char)fr;
            residuals(&B, Tt, Qt, okt, 8, res + 16 * t);
            continue;
        }
        for (int s = 0; s < 8; s++) {
            double Wq[2][3] = {{0, 0, 0}, {0, 0, 0}}; int okw[2] = {0, 0}, wf = 0;
            if (ok3[s]) wf = wrist(&B, P3[s], T06, h ? h[3] : 0.0, Wq, okw);
            if (wf && ok3[s]) fr = 1;
            for (int w = 0; w < 2; w++) {
                double *q = Qt + 6 * (2 * s + w);
                q[0] = P3[s][0]; q[1] = P3[s][1]; q[2] = P3[s][2];
                q[3] = Wq[w][0]; q[4] = Wq[w][1]; q[5] = Wq[w][2];
                okt[2 * s + w] = (unsigned char)(ok3[s] && okw[w]);
            }
        }
        free_out[t] = (unsigned char)fr;
        residuals(&B, Tt, Qt, okt, 16, res + 32 * t);
    }
}

/* The solution of T (4x4 world) within the limits nearest to q0 (n values, or NULL:
   zeros), by the summed scaled distance: each R joint at its value q + 2 pi k
   within [lo, hi] nearest to q0 (a joint without limits in (-pi, pi]), the
   candidates whose residual exceeds tol_p, tol_a skipped. Returns 1 and writes q
   (n) and res (2) when there is one, else 0. */
int rk_closed_nearest(const double *blk, const double *T, const double *q0,
                      const double *lo, const double *hi, const double *scale,
                      double slack, double tol_p, double tol_a, double *q, double *res) {
    Blk B; unpack(blk, &B);
    int n = B.n, S = B.kind == 0 ? 16 : (B.kind == 1 ? 8 : 2), found = 0;
    double Q[16 * 6], R[16 * 2], best = INFINITY;
    unsigned char ok[16], fr;
    rk_closed(blk, 1, T, q0, Q, ok, &fr, R);        /* a free joint: its value in q0 */
    for (int s = 0; s < S; s++) {
        if (!ok[s] || R[2 * s] > tol_p || R[2 * s + 1] > tol_a) continue;
        double v[6], dist = 0.0; int inside = 1;
        for (int j = 0; j < n && inside; j++) {
            double x = Q[n * s + j], c = q0 ? q0[j] : 0.0, sl = slack * scale[j];
            if (B.r[j].rot && !(isfinite(lo[j]) || isfinite(hi[j]))) {
                x = remainder(x, 2 * PI);             /* in [-pi, pi] */
                if (x <= -PI) x += 2 * PI;
            } else if (B.r[j].rot) {
                double k0 = round((c - x) / (2 * PI)), bestd = INFINITY, pick = x;
                for (int dk = -2; dk <= 2; dk++) {
                    double y = x + 2 * PI * (k0 + dk);
                    if (y < lo[j] - sl || y > hi[j] + sl) continue;
                    if (fabs(y - c) < bestd) { bestd = fabs(y - c); pick = y; }
                }
                if (!isfinite(bestd)) {       /* the range is far from q0: its nearest end */
                    double y = isfinite(lo[j]) ? lo[j] + remainder(x - lo[j], 2 * PI) : x;
                    if (y < lo[j] - sl) y += 2 * PI;
                    if (isfinite(hi[j]) && y > hi[j] + sl) { inside = 0; break; }
                    pick = y;
                }
                x = pick;
            }
            if (x < lo[j] - sl || x > hi[j] + sl) { inside = 0; break; }
            if (x < lo[j]) x = lo[j];
            if (x > hi[j]) x = hi[j];
            v[j] = x; dist += fabs(x - c) / scale[j];
        }
        if (inside && dist < best) {
            best = dist; found = 1;
            for (int j = 0; j < n; j++) q[j] = v[j];
            res[0] = R[2 * s]; res[1] = R[2 * s + 1];
        }
    }
    return found;
}
"""
