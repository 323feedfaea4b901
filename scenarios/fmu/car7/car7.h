/* The linear 7-DOF ride model (body heave, roll, pitch; four wheel heaves) written from the
   equations of twincar's docs/model.md, independently of twincar's own code, as the model of a
   test FMU (fmi2.c, fmi3.c). State: x = [q - q_s; q'] about the static equilibrium q_s on the
   road the car stands on when initialisation ends. Axes ISO 8855; corners FL, FR, RL, RR.

   Compile-time faults for the importer's failure tests (-DCAR7_FAULT=n): 1 the step at
   t >= 0.5 s fails with a logged error, 2 the outputs go NaN from t >= 0.5 s, 3 the step at
   t >= 0.5 s never returns, 4 the step at t >= 0.5 s dereferences a null pointer, 5 every step prints a line to standard
   output (as native code may; no fault of the model's). */
#ifndef CAR7_H
#define CAR7_H

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef CAR7_FAULT
#define CAR7_FAULT 0
#endif

/* Parameters, by value reference 0 ..: the sedan's values as start values. */
enum {
    P_M, P_IXX, P_IYY, P_A, P_B, P_TF, P_TR, P_G,
    P_MU_F, P_MU_R, P_KS_F, P_KS_R, P_CS_F, P_CS_R, P_KT_F, P_KT_R, P_CT_F, P_CT_R,
    P_KB_F, P_KB_R, NP
};
static const double CAR7_START[NP] = {
    1200.0, 450.0, 2000.0, 1.2, 1.5, 1.5, 1.5, 9.81,
    40.0, 35.0, 20000.0, 18000.0, 1500.0, 1300.0, 200000.0, 200000.0, 0.0, 0.0,
    0.0, 0.0
};

/* Value references of the inputs and outputs. */
#define VR_HEIGHT 100 /* road height under FL, FR, RL, RR, m: 100 .. 103 */
#define VR_RATE 104   /* its rate, m/s: 104 .. 107 */
#define VR_OUT 200    /* the 18 outputs below: 200 .. 217 */
#define VR_STATE 300  /* ME: the 14 states, 300 .. 313, and their derivatives, 400 .. 413 */
#define VR_DER 400
#define NOUT 18
#define NQ 7
#define NX 14

/* The CG's height above the road at rest, m: the absolute heave output starts here, not at 0. */
#define CAR7_CG_HEIGHT 0.55
/* Largest integration substep inside a communication step, s: RK4 at 0.1 ms resolves the wheel
   hop (about 12 Hz) to a relative error near 1e-10. */
#define CAR7_SUBSTEP 1e-4

typedef struct {
    double p[NP];
    double h[4], r[4];  /* inputs */
    double dh[4];       /* CS: the heights' first derivatives set for the coming step */
    int has_dh;
    double t_in;        /* when the inputs were set */
    double w0[4];       /* the road at the start, mean removed */
    double w0_mean;
    double qs[NQ], fs[4];
    double m[NQ], k[NQ][NQ], c[NQ][NQ];
    double x[NX];
    double t;
} Car7;

static void car7_corner(const Car7 *s, int i, double *x, double *y) {
    *x = i < 2 ? s->p[P_A] : -s->p[P_B];
    double t = i < 2 ? s->p[P_TF] : s->p[P_TR];
    *y = (i % 2 == 0) ? t / 2 : -t / 2;
}

static double car7_axle(const Car7 *s, int i, int front_key) {
    return s->p[front_key + (i < 2 ? 0 : 1)];
}

/* M, K and C from the parameters (docs/model.md, "Entries" and "Anti-roll bars"). */
static void car7_matrices(Car7 *s) {
    memset(s->k, 0, sizeof s->k);
    memset(s->c, 0, sizeof s->c);
    s->m[0] = s->p[P_M];
    s->m[1] = s->p[P_IXX];
    s->m[2] = s->p[P_IYY];
    for (int i = 0; i < 4; i++) {
        double xi, yi;
        car7_corner(s, i, &xi, &yi);
        s->m[3 + i] = car7_axle(s, i, P_MU_F);
        double g[NQ] = {-1.0, -yi, xi, 0, 0, 0, 0};
        g[3 + i] = 1.0;
        double ks = car7_axle(s, i, P_KS_F), cs = car7_axle(s, i, P_CS_F);
        for (int a = 0; a < NQ; a++)
            for (int b = 0; b < NQ; b++) {
                s->k[a][b] += ks * g[a] * g[b];
                s->c[a][b] += cs * g[a] * g[b];
            }
        s->k[3 + i][3 + i] += car7_axle(s, i, P_KT_F);
        s->c[3 + i][3 + i] += car7_axle(s, i, P_CT_F);
    }
    for (int axle = 0; axle < 2; axle++) {
        int l = 2 * axle, r = l + 1;
        double t = axle == 0 ? s->p[P_TF] : s->p[P_TR];
        double ka = axle == 0 ? s->p[P_KB_F] : s->p[P_KB_R];
        double h[NQ] = {0, -t, 0, 0, 0, 0, 0};
        h[3 + l] = 1.0;
        h[3 + r] = -1.0;
        for (int a = 0; a < NQ; a++)
            for (int b = 0; b < NQ; b++) s->k[a][b] += ka / (t * t) * h[a] * h[b];
    }
}

/* Solves A x = b (n <= 7) by Gaussian elimination with partial pivoting; 0 on a singular A. */
static int car7_solve(double a[NQ][NQ], double *b, int n) {
    for (int col = 0; col < n; col++) {
        int piv = col;
        for (int r = col + 1; r < n; r++)
            if (fabs(a[r][col]) > fabs(a[piv][col])) piv = r;
        if (a[piv][col] == 0.0) return 0;
        for (int j = 0; j < n; j++) {
            double tmp = a[col][j];
            a[col][j] = a[piv][j];
            a[piv][j] = tmp;
        }
        double tb = b[col];
        b[col] = b[piv];
        b[piv] = tb;
        for (int r = col + 1; r < n; r++) {
            double f = a[r][col] / a[col][col];
            for (int j = col; j < n; j++) a[r][j] -= f * a[col][j];
            b[r] -= f * b[col];
        }
    }
    for (int r = n - 1; r >= 0; r--) {
        for (int j = r + 1; j < n; j++) b[r] -= a[r][j] * b[j];
        b[r] /= a[r][r];
    }
    return 1;
}

/* Static equilibrium on the inputs' road: K q_s = K_w (w - mean w) + f_g, then the tyre loads. */
static int car7_initialise(Car7 *s) {
    car7_matrices(s);
    s->w0_mean = 0.25 * (s->h[0] + s->h[1] + s->h[2] + s->h[3]);
    double a[NQ][NQ];
    memcpy(a, s->k, sizeof a);
    double b[NQ] = {-s->p[P_M] * s->p[P_G], 0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 4; i++) {
        s->w0[i] = s->h[i] - s->w0_mean;
        b[3 + i] = car7_axle(s, i, P_KT_F) * s->w0[i] - s->m[3 + i] * s->p[P_G];
    }
    if (!car7_solve(a, b, NQ)) return 0;
    memcpy(s->qs, b, sizeof b);
    for (int i = 0; i < 4; i++) s->fs[i] = car7_axle(s, i, P_KT_F) * (s->w0[i] - s->qs[3 + i]);
    memset(s->x, 0, sizeof s->x);
    return 1;
}

/* The road's deviation d_i and its rate at time t: a first-order hold from the inputs' time when
   the heights' derivatives were set, the inputs held otherwise. */
static void car7_road(const Car7 *s, double t, double d[4], double dd[4]) {
    for (int i = 0; i < 4; i++) {
        double h = s->h[i] + (s->has_dh ? s->dh[i] * (t - s->t_in) : 0.0);
        d[i] = h - s->w0_mean - s->w0[i];
        dd[i] = s->has_dh ? s->dh[i] : s->r[i];
    }
}

/* x' = f(x) with the road's deviation d and rate dd: q'' = M^-1 (K_w d + C_w d' - K dq - C dq'). */
static void car7_derivative(const Car7 *s, const double *x, const double d[4], const double dd[4],
                            double *xdot) {
    for (int a = 0; a < NQ; a++) {
        double f = 0.0;
        for (int b = 0; b < NQ; b++) f -= s->k[a][b] * x[b] + s->c[a][b] * x[NQ + b];
        if (a >= 3) {
            int i = a - 3;
            f += car7_axle(s, i, P_KT_F) * d[i] + car7_axle(s, i, P_CT_F) * dd[i];
        }
        xdot[a] = x[NQ + a];
        xdot[NQ + a] = f / s->m[a];
    }
}

/* Advances the state from s->t by `h` with classical RK4 in substeps of at most CAR7_SUBSTEP. */
static void car7_advance(Car7 *s, double h) {
    int n = (int)ceil(h / CAR7_SUBSTEP - 1e-9);
    if (n < 1) n = 1;
    double dt = h / n;
    for (int step = 0; step < n; step++) {
        double t = s->t + step * dt;
        double k1[NX], k2[NX], k3[NX], k4[NX], y[NX], d[4], dd[4];
        car7_road(s, t, d, dd);
        car7_derivative(s, s->x, d, dd, k1);
        for (int j = 0; j < NX; j++) y[j] = s->x[j] + 0.5 * dt * k1[j];
        car7_road(s, t + 0.5 * dt, d, dd);
        car7_derivative(s, y, d, dd, k2);
        for (int j = 0; j < NX; j++) y[j] = s->x[j] + 0.5 * dt * k2[j];
        car7_derivative(s, y, d, dd, k3);
        for (int j = 0; j < NX; j++) y[j] = s->x[j] + dt * k3[j];
        car7_road(s, t + dt, d, dd);
        car7_derivative(s, y, d, dd, k4);
        for (int j = 0; j < NX; j++)
            s->x[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
    }
    s->t += h;
}

/* The 18 outputs at the present state with the present inputs (rates as given, not the hold):
   body.z (absolute CG height, m), body.roll_deg (deg), body.pitch (rad), body.az, body.roll_acc,
   body.pitch_acc, wheel_*.z, susp_*.defl (compression from static), tyre_*.Fz (total load). */
static void car7_outputs(const Car7 *s, double *out) {
    double d[4], xdot[NX];
    for (int i = 0; i < 4; i++) d[i] = s->h[i] - s->w0_mean - s->w0[i];
    car7_derivative(s, s->x, d, s->r, xdot);
    const double *q = s->x, *v = s->x + NQ;
    out[0] = CAR7_CG_HEIGHT + s->qs[0] + q[0];
    out[1] = q[1] * 180.0 / M_PI;
    out[2] = q[2];
    out[3] = xdot[NQ + 0];
    out[4] = xdot[NQ + 1];
    out[5] = xdot[NQ + 2];
    for (int i = 0; i < 4; i++) {
        double xi, yi;
        car7_corner(s, i, &xi, &yi);
        out[6 + i] = q[3 + i];
        out[10 + i] = q[3 + i] - (q[0] + yi * q[1] - xi * q[2]);
        out[14 + i] = s->fs[i] + car7_axle(s, i, P_KT_F) * (d[i] - q[3 + i]) +
                      car7_axle(s, i, P_CT_F) * (s->r[i] - v[3 + i]);
    }
#if CAR7_FAULT == 2
    if (s->t >= 0.5)
        for (int j = 0; j < NOUT; j++) out[j] = NAN;
#endif
}

/* The injected faults of a step at time t; 0 when the step may go on. */
static int car7_fault(double t) {
#if CAR7_FAULT == 1
    return t >= 0.5;
#elif CAR7_FAULT == 3
    if (t >= 0.5)
        for (volatile int spin = 1; spin;) {
        }
#elif CAR7_FAULT == 4
    if (t >= 0.5) return *(volatile int *)0;
#elif CAR7_FAULT == 5
    printf("car7: step at t = %g\n", t);
    fflush(stdout);
#endif
    (void)t;
    return 0;
}

/* Reads or writes value reference `vr` (a parameter, input, output or ME state/derivative). */
static int car7_get(const Car7 *s, unsigned vr, double *value) {
    if (vr < NP) *value = s->p[vr];
    else if (vr >= VR_HEIGHT && vr < VR_HEIGHT + 4) *value = s->h[vr - VR_HEIGHT];
    else if (vr >= VR_RATE && vr < VR_RATE + 4) *value = s->r[vr - VR_RATE];
    else if (vr >= VR_OUT && vr < VR_OUT + NOUT) {
        double out[NOUT];
        car7_outputs(s, out);
        *value = out[vr - VR_OUT];
    } else if (vr >= VR_STATE && vr < VR_STATE + NX) *value = s->x[vr - VR_STATE];
    else if (vr >= VR_DER && vr < VR_DER + NX) {
        double d[4], dd[4], xdot[NX];
        car7_road(s, s->t, d, dd);
        car7_derivative(s, s->x, d, dd, xdot);
        *value = xdot[vr - VR_DER];
    } else return 0;
    return 1;
}

static int car7_set(Car7 *s, unsigned vr, double value) {
    if (vr < NP) s->p[vr] = value;
    else if (vr >= VR_HEIGHT && vr < VR_HEIGHT + 4) s->h[vr - VR_HEIGHT] = value;
    else if (vr >= VR_RATE && vr < VR_RATE + 4) s->r[vr - VR_RATE] = value;
    else return 0;
    s->t_in = s->t;
    s->has_dh = 0;
    return 1;
}

static Car7 *car7_new(void) {
    Car7 *s = calloc(1, sizeof(Car7));
    if (s) memcpy(s->p, CAR7_START, sizeof s->p);
    return s;
}

#endif
