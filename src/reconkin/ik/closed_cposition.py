"""The C of joints 1–3 of the closed form, a part of
:data:`reconkin.ik.closed_csource.SOURCE` (which defines the types and subproblems
it uses): the point w(q₃), the two equations and their elimination, the roots of
joint 3's equation, and the back-substitution of joints 2 and 1 — the steps of
:class:`reconkin.ik.positioner.Positioner`, in the same order.
"""

from __future__ import annotations

__all__ = ["POSITION"]

POSITION = r"""
/* --- joints 1-3 --------------------------------------------------------------- */
static void w_of(const Blk *B, double q3, double *w) {
    const Row *r2 = &B->r[1], *r3 = &B->r[2];
    double th = r3->rot ? r3->th + q3 : r3->th, d = r3->rot ? r3->d : r3->d + q3;
    double c = cos(th), s = sin(th);
    double hx = c * B->c3[0] - s * B->c3[1], hy = s * B->c3[0] + c * B->c3[1];
    double hz = B->c3[2] + d;
    w[0] = r2->a + hx; w[1] = r2->ca * hy - r2->sa * hz; w[2] = r2->sa * hy + r2->ca * hz;
}

typedef struct { double w[3], gx, gy, gz, rho, beta, gamma; } Terms;

static void terms(const Blk *B, const Pose *P, double q3, Terms *t) {
    const Row *r1 = &B->r[0], *r2 = &B->r[1];
    w_of(B, q3, t->w);
    double wx = t->w[0], wy = t->w[1], wz = t->w[2];
    if (B->cas == 0 || B->cas == 2) {            /* joint 2 R */
        t->gz = wz + r2->d; t->rho = wx * wx + wy * wy;
    } else {
        double c = cos(r2->th), s = sin(r2->th);
        t->gx = c * wx - s * wy; t->gy = s * wx + c * wy;
    }
    if (B->cas == 0) {
        t->beta = P->pz - r1->d - r1->ca * t->gz;
        t->gamma = P->K - t->rho - t->gz * t->gz;
    } else if (B->cas == 1) {
        t->beta = P->pz - r1->d - r1->sa * t->gy;
        t->gamma = P->K - 2 * r1->a * t->gx - t->gx * t->gx - t->gy * t->gy;
    } else if (B->cas == 2) {
        t->gamma = P->px - r1->a;
        t->beta = P->py + r1->sa * t->gz;
    }
}

static double residual(const Blk *B, const Pose *P, double q3) {
    const Row *r1 = &B->r[0];
    Terms t; terms(B, P, q3, &t);
    if (B->cas == 3) return r1->a + t.gx - P->px;
    if (B->sub != 0) return B->sub == 1 ? t.gamma : t.beta;
    if (B->cas == 0)
        return (t.gamma / (2 * r1->a)) * (t.gamma / (2 * r1->a))
               + (t.beta / r1->sa) * (t.beta / r1->sa) - t.rho;
    if (B->cas == 1) return (t.beta / r1->ca) * (t.beta / r1->ca) - t.gamma;
    return t.gamma * t.gamma + (t.beta / r1->ca) * (t.beta / r1->ca) - t.rho;
}

/* Durand-Kerner: the D roots of the monic polynomial a (a[0] = 1, highest first) */
static void dk(int D, const double complex *a, double complex *z) {
    double R = 1.0;
    for (int k = 1; k <= D; k++) if (cabs(a[k]) + 1 > R) R = cabs(a[k]) + 1;
    for (int k = 0; k < D; k++) z[k] = R * cpow(0.4 + 0.9 * I, k);
    for (int it = 0; it < 500; it++) {
        double big = 0.0;
        for (int k = 0; k < D; k++) {
            double complex p = a[0], den = 1.0;
            for (int j = 1; j <= D; j++) p = p * z[k] + a[j];
            for (int j = 0; j < D; j++) if (j != k) den *= z[k] - z[j];
            if (den == 0) den = 1e-300;
            double complex step = p / den;
            z[k] -= step;
            double rel = cabs(step) / (1 + cabs(z[k]));
            if (rel > big) big = rel;
        }
        if (big < 1e-16) break;
    }
}

/* roots of joint 3's equation: q[4], ok[4]; returns 1 when f does not depend on q3 */
static int roots3(const Blk *B, const Pose *P, double sample, double *q, int *ok) {
    int D = B->degree;
    for (int k = 0; k < 4; k++) { q[k] = 0.0; ok[k] = 0; }
    if (D == 0) {
        double spread = B->r[2].rot ? PI / 2 : (B->hi - B->lo) / 4;
        double offs[4] = {0.0, 1.0, 2.0, -1.0};
        for (int k = 0; k < 4; k++) { q[k] = sample + spread * offs[k]; ok[k] = 1; }
        return 1;
    }
    if (B->r[2].rot) {
        int M = 2 * D + 2;
        double complex c[3] = {0, 0, 0};
        for (int j = 0; j < M; j++) {
            double th = 2 * PI * j / M, f = residual(B, P, th);
            for (int k = 0; k <= D; k++) c[k] += f * cexp(-I * k * th) / M;
        }
        if (D == 1) {
            double A = 2 * creal(c[1]), Bq = -2 * cimag(c[1]), C = -creal(c[0]);
            double sc = hypot(A, Bq) > fabs(C) ? hypot(A, Bq) : fabs(C);
            cos_sin(A, Bq, C, sc, q, ok);
            for (int k = 0; k < 2; k++) q[k] = remainder(q[k], 2 * PI);
            return 0;
        }
        double complex a[5] = {1.0, c[1] / c[2], c[0] / c[2], conj(c[1]) / c[2],
                               conj(c[2]) / c[2]}, z[4];
        dk(4, a, z);
        for (int k = 0; k < 4; k++) {
            if (fabs(cabs(z[k]) - 1.0) > ROOT_TOL) continue;
            double th = carg(z[k]);
            for (int s = 0; s < 2; s++) {
                double complex e1 = cexp(I * th), e2 = e1 * e1;
                double val = creal(c[0]) + 2 * creal(c[1] * e1) + 2 * creal(c[2] * e2);
                double der = 2 * creal(I * c[1] * e1) + 4 * creal(I * c[2] * e2);
                if (der != 0) {
                    double st = val / der;
                    if (st > 0.1) st = 0.1; if (st < -0.1) st = -0.1;
                    th -= st;
                }
            }
            q[k] = remainder(th, 2 * PI); ok[k] = 1;
        }
        return 0;
    }
    /* a length: D + 1 Chebyshev samples in x / L, the Vandermonde system solved */
    int M = D + 1;
    double V[5][6], y[5];
    for (int j = 0; j < M; j++) {
        y[j] = cos(PI * (j + 0.5) / M);
        for (int k = 0; k < M; k++) V[j][k] = pow(y[j], M - 1 - k);
        V[j][M] = residual(B, P, y[j] * B->L);
    }
    for (int c = 0; c < M; c++) {                     /* Gauss-Jordan, partial pivoting */
        int piv = c;
        for (int r = c + 1; r < M; r++) if (fabs(V[r][c]) > fabs(V[piv][c])) piv = r;
        for (int k = 0; k <= M; k++) { double x = V[c][k]; V[c][k] = V[piv][k]; V[piv][k] = x; }
        for (int r = 0; r < M; r++) {
            if (r == c) continue;
            double f = V[r][c] / V[c][c];
            for (int k = c; k <= M; k++) V[r][k] -= f * V[c][k];
        }
    }
    double cf[5];
    for (int k = 0; k < M; k++) cf[k] = V[k][M] / V[k][k];
    if (D == 1) { q[0] = -cf[1] / cf[0] * B->L; ok[0] = 1; return 0; }
    if (D == 2) {
        double a = cf[0], b = cf[1], k = cf[2], disc = b * b - 4 * a * k;
        double big = fabs(4 * a * k) > b * b ? fabs(4 * a * k) : b * b;
        if (disc < -ROOT_TOL * big) return 0;
        double qq = -0.5 * (b + copysign(sqrt(disc > 0 ? disc : 0.0), b));
        q[0] = qq / a * B->L; q[1] = (qq != 0 ? k / qq : 0.0) * B->L;
        ok[0] = ok[1] = 1;
        return 0;
    }
    double complex a[5], z[4];
    for (int k = 0; k <= D; k++) a[k] = cf[k] / cf[0];
    dk(D, a, z);
    for (int k = 0; k < D; k++) {
        double zr = cabs(z[k]) > 1 ? cabs(z[k]) : 1.0;
        if (fabs(cimag(z[k])) > ROOT_TOL * zr) continue;
        double r = creal(z[k]);
        for (int s = 0; s < 2; s++) {
            double val = 0, der = 0;
            for (int j = 0; j <= D; j++) { der = der * r + val; val = val * r + cf[j]; }
            if (der != 0) r -= val / der;
        }
        q[k] = r * B->L; ok[k] = 1;
    }
    return 0;
}

static void pose_of(const Blk *B, const double *p, Pose *P) {
    const Row *r1 = &B->r[0];
    P->p[0] = p[0]; P->p[1] = p[1]; P->p[2] = p[2];
    if (B->cas == 0 || B->cas == 1) {
        P->pz = p[2];
        P->K = p[0] * p[0] + p[1] * p[1] + p[2] * p[2] - 2 * r1->d * p[2]
               + r1->d * r1->d - r1->a * r1->a;
    } else {
        double c = cos(r1->th), s = sin(r1->th);
        P->px = c * p[0] + s * p[1]; P->py = -s * p[0] + c * p[1]; P->pz = p[2];
    }
}

/* joints 1-3 of the point p: Q[8][3], ok[8]; returns 1 when joint 3 is free */
static int position(const Blk *B, const double *p, double sample, double (*Q)[3], int *ok) {
    const Row *r1 = &B->r[0], *r2 = &B->r[1];
    Pose P; pose_of(B, p, &P);
    double q3[4]; int ok3[4];
    int fr = roots3(B, &P, sample, q3, ok3);
    for (int k = 0; k < 4; k++) {
        if (!ok3[k]) {
            ok[2 * k] = ok[2 * k + 1] = 0;
            for (int b = 0; b < 2; b++) Q[2 * k + b][0] = Q[2 * k + b][1] = Q[2 * k + b][2] = 0.0;
            continue;
        }
        Terms t; terms(B, &P, q3[k], &t);
        double gx[2] = {0, 0}, gy[2] = {0, 0}, gz[2] = {0, 0}, q2[2] = {0, 0};
        int okb[2] = {1, 0};
        double sc = t.rho + B->L * B->L;
        if (B->cas == 0 || B->cas == 2) {
            double x2 = 0;
            int root = 0;   /* 1: gx = ±sqrt, 2: gy = ±sqrt */
            if (B->cas == 0 && B->sub == 1) { gy[0] = t.beta / r1->sa; x2 = t.rho - gy[0] * gy[0]; root = 1; }
            else if (B->cas == 0 && B->sub == 2) { gx[0] = t.gamma / (2 * r1->a); x2 = t.rho - gx[0] * gx[0]; root = 2; }
            else if (B->cas == 2 && B->sub == 3) { gx[0] = t.gamma; x2 = t.rho - t.gamma * t.gamma; root = 2; }
            else {
                gx[0] = B->cas == 0 ? t.gamma / (2 * r1->a) : t.gamma;
                gy[0] = t.beta / (B->cas == 0 ? r1->sa : r1->ca);
            }
            if (root) {
                double s = sqrt(x2 > 0 ? x2 : 0.0);
                okb[0] = okb[1] = x2 >= -SQRT_TOL * sc;
                if (root == 1) { gy[1] = gy[0]; gx[0] = s; gx[1] = -s; }
                else { gx[1] = gx[0]; gy[0] = s; gy[1] = -s; }
            }
            double base = atan2(t.w[1], t.w[0]);
            for (int b = 0; b < 2; b++) { gz[b] = t.gz; q2[b] = atan2(gy[b], gx[b]) - base - r2->th; }
        } else {
            gx[0] = gx[1] = t.gx; gy[0] = gy[1] = t.gy;
            if (B->cas == 1 && B->sub == 3) {
                double s = sqrt(t.gamma > 0 ? t.gamma : 0.0);
                okb[0] = okb[1] = t.gamma >= -SQRT_TOL * (fabs(P.K) + B->L * B->L);
                gz[0] = s; gz[1] = -s;
            } else if (B->cas == 1) {
                gz[0] = t.beta / r1->ca;
            } else {
                gz[0] = (r1->ca * t.gy - P.py) / r1->sa;
            }
            for (int b = 0; b < 2; b++) q2[b] = gz[b] - t.w[2] - r2->d;
        }
        for (int b = 0; b < 2; b++) {
            int s = 2 * k + b;
            ok[s] = ok3[k] && okb[b];
            double vx = r1->a + gx[b], vy = r1->ca * gy[b] - r1->sa * gz[b];
            double vz = r1->sa * gy[b] + r1->ca * gz[b];
            Q[s][0] = (B->cas <= 1) ? atan2(p[1], p[0]) - atan2(vy, vx) - r1->th
                                     : P.pz - vz - r1->d;
            Q[s][1] = q2[b]; Q[s][2] = q3[k];
        }
    }
    return fr;
}

"""
