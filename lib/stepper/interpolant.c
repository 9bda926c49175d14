/* The interpolant of the last accepted step: dense output and the search for
 * stop events inside the step.
 *
 * Over a step from t0 to t1 = t0 + h, with theta = (t - t0)/h, every method
 * gives the positions as
 *   y(theta) = y0 + theta (d + (1 - theta) (r3 + theta (r4 + (1 - theta) r5))),
 *   d = y1 - y0,  r3 = h f0 - d,  r4 = d - h f1 - r3,
 * where f0, f1 are the velocities at the ends: r5 = 0 is the cubic Hermite
 * interpolant, and a method with its own continuous extension supplies r5
 * (ops->dense_r5; Dormand & Prince's 4th-order one, Hairer, Norsett & Wanner
 * I, II.6). In powers of theta: y = p0 + p1 theta + ... + p4 theta^4 with
 *   p0 = y0, p1 = h f0, p2 = r4 + r5 - r3, p3 = -r4 - 2 r5, p4 = r5.
 *
 * A distance |y_i - y_j| along it is the root of a polynomial of degree 8 in
 * theta, so whether it falls below a threshold L anywhere in the step is
 * decided rigorously (up to rounding): the Bernstein coefficients of
 * |y_i - y_j|^2 - L^2 on an interval bound it from below there; intervals whose
 * bound is negative are halved (de Casteljau) until the sign is settled or the
 * first point below L is pinned to ~1e-15 of the step. */
#include <math.h>
#include <string.h>

#include "internal/stepper_impl.h"

#define DEG 8 /* degree of a squared distance along a quartic */

/* Subdivide until an interval is this narrow (a fraction of the step): the
 * crossing's time is then known to rounding of t, its distance to ~1e-14 d. */
#define THETA_RESOLUTION 1e-15

void hf__interp_build(hf_stepper *st, double t0, double t1, const double *origin0) {
  const size_t n3 = st->n3;
  const double h = t1 - t0;
  hf__interp *ip = &st->interp;
  ip->t0 = t0;
  ip->t1 = t1;
  memcpy(ip->origin, st->origin, sizeof ip->origin);
  for (size_t i = 0; i < n3; i++) {
    const int a = (int)(i % 3);
    /* y0 in the end's frame (the origin moved at the accept): differences stay small */
    ip->y0[i] = st->ev_y0[i] + (origin0[a] - st->origin[a]);
  }
  memcpy(ip->y1, st->y, n3 * sizeof(double));
  memcpy(ip->f0, st->ev_k0, n3 * sizeof(double));
  memcpy(ip->f1, st->k[0], n3 * sizeof(double));
  ip->own = st->ops->dense_r5 != NULL;
  if (ip->own) st->ops->dense_r5(st, h, ip->f0, ip->f1, ip->r5);
  /* powers of theta, for the event search */
  for (size_t i = 0; i < n3; i++) {
    const double d = ip->y1[i] - ip->y0[i], r3 = h * ip->f0[i] - d, r4 = d - h * ip->f1[i] - r3;
    const double r5 = ip->own ? ip->r5[i] : 0.0;
    ip->p[0][i] = h * ip->f0[i];
    ip->p[1][i] = r4 + r5 - r3;
    ip->p[2][i] = -r4 - 2.0 * r5;
    ip->p[3][i] = r5;
  }
}

void hf__interp_eval(const hf_stepper *st, double tq, double *y) {
  const hf__interp *ip = &st->interp;
  const double h = ip->t1 - ip->t0, th = (tq - ip->t0) / h;
  if (!ip->own) {
    /* cubic Hermite, in its basis functions */
    const double h00 = (1.0 + 2.0 * th) * (1.0 - th) * (1.0 - th), h10 = th * (1.0 - th) * (1.0 - th);
    const double h01 = th * th * (3.0 - 2.0 * th), h11 = th * th * (th - 1.0);
    for (size_t i = 0; i < st->n3; i++)
      y[i] = h00 * ip->y0[i] + h01 * ip->y1[i] + h * (h10 * ip->f0[i] + h11 * ip->f1[i]);
    return;
  }
  const double u = 1.0 - th;
  for (size_t i = 0; i < st->n3; i++) {
    const double d = ip->y1[i] - ip->y0[i], r3 = h * ip->f0[i] - d, r4 = d - h * ip->f1[i] - r3;
    y[i] = ip->y0[i] + th * (d + u * (r3 + th * (r4 + u * ip->r5[i])));
  }
}

/* Power coefficients (degree <= 4, vectors) of y_i(theta) - y_j(theta). */
static void pair_poly(const hf__interp *ip, size_t i, size_t j, double c[5][3]) {
  for (int a = 0; a < 3; a++) {
    c[0][a] = ip->y0[3 * i + a] - ip->y0[3 * j + a];
    for (int k = 0; k < 4; k++) c[k + 1][a] = ip->p[k][3 * i + a] - ip->p[k][3 * j + a];
  }
}

/* Binomial coefficients C(m, i), m <= DEG. */
static double binom(int m, int i) {
  double r = 1.0;
  for (int k = 1; k <= i; k++) r = r * (double)(m - i + k) / (double)k;
  return r;
}

/* Bernstein coefficients on [0, 1] of |c(theta)|^2 - L^2. */
static void squared_distance_bernstein(const double c[5][3], double L, double b[DEG + 1]) {
  double a[DEG + 1] = {0};
  for (int k = 0; k <= 4; k++)
    for (int l = 0; l <= 4; l++) a[k + l] += c[k][0] * c[l][0] + c[k][1] * c[l][1] + c[k][2] * c[l][2];
  a[0] -= L * L;
  for (int m = 0; m <= DEG; m++) {
    double s = 0.0;
    for (int i = 0; i <= m; i++) s += binom(m, i) / binom(DEG, i) * a[i];
    b[m] = s;
  }
}

/* The first theta in [lo, hi] where the polynomial with Bernstein coefficients
 * b (on [lo, hi]) is negative: 1 and *hit (the polynomial is >= 0 on
 * [lo, *hit - THETA_RESOLUTION]), or 0 when it is >= 0 on [lo, hi] (to
 * rounding). */
static int first_negative(const double b[DEG + 1], double lo, double hi, double *hit) {
  double mn = b[0];
  for (int m = 1; m <= DEG; m++) mn = fmin(mn, b[m]);
  if (mn >= 0.0) return 0; /* the control polygon bounds it: no crossing here */
  if (b[0] < 0.0) {
    *hit = lo;
    return 1;
  }
  if (hi - lo <= THETA_RESOLUTION) {
    if (b[DEG] < 0.0) {
      *hit = hi;
      return 1;
    }
    return 0; /* touches the threshold within rounding */
  }
  /* de Casteljau at the midpoint: left and right halves */
  double w[DEG + 1], left[DEG + 1], right[DEG + 1];
  memcpy(w, b, sizeof w);
  for (int r = 0; r <= DEG; r++) {
    left[r] = w[0];
    right[DEG - r] = w[DEG - r];
    for (int m = 0; m < DEG - r; m++) w[m] = 0.5 * (w[m] + w[m + 1]);
  }
  const double mid = 0.5 * (lo + hi);
  return first_negative(left, lo, mid, hit) || first_negative(right, mid, hi, hit);
}

int hf__interp_first_below(const hf_stepper *st, size_t i, size_t j, double L, double *theta) {
  double c[5][3], b[DEG + 1];
  pair_poly(&st->interp, i, j, c);
  squared_distance_bernstein(c, L, b);
  return first_negative(b, 0.0, 1.0, theta);
}

int hf__interp_may_come_within(const hf_stepper *st, size_t i, size_t j, double L) {
  double c[5][3];
  pair_poly(&st->interp, i, j, c);
  /* |y_i - y_j| >= |its value at theta = 1| - sum_k>=1 |c_k| (1-norms bound 2-norms) */
  double dev = 0.0, e[3];
  for (int a = 0; a < 3; a++) {
    e[a] = c[0][a];
    for (int k = 1; k <= 4; k++) {
      e[a] += c[k][a];
      dev += fabs(c[k][a]);
    }
  }
  const double reach = L + dev;
  return e[0] * e[0] + e[1] * e[1] + e[2] * e[2] < reach * reach;
}
