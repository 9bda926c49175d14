/* Explicit Runge–Kutta steppers: Euler, classical RK4, Dormand–Prince 5(4). */
#include <math.h>
#include <string.h>

#include "internal/stepper_impl.h"

/* out = y + h * sum_j a[j] k[j] */
static void combine(size_t n, const double *y, double h, int nst, const double *a,
                    double *const *k, double *out) {
  for (size_t i = 0; i < n; i++) {
    double s = 0.0;
    for (int j = 0; j < nst; j++) s += a[j] * k[j][i];
    out[i] = y[i] + h * s;
  }
}

static int euler_trial(hf_stepper *st, double t, const double *y, double h, double *ynew,
                       double *err) {
  (void)t;
  for (size_t i = 0; i < st->n3; i++) ynew[i] = y[i] + h * st->k[0][i];
  *err = 0.0;
  return HF_OK;
}

static int rk4_trial(hf_stepper *st, double t, const double *y, double h, double *ynew,
                     double *err) {
  const size_t n = st->n3;
  double *const *k = st->k;
  int rc;
  for (size_t i = 0; i < n; i++) st->ytmp[i] = y[i] + 0.5 * h * k[0][i];
  if ((rc = hf__stepper_rhs(st, t + 0.5 * h, st->ytmp, k[1]))) return rc;
  for (size_t i = 0; i < n; i++) st->ytmp[i] = y[i] + 0.5 * h * k[1][i];
  if ((rc = hf__stepper_rhs(st, t + 0.5 * h, st->ytmp, k[2]))) return rc;
  for (size_t i = 0; i < n; i++) st->ytmp[i] = y[i] + h * k[2][i];
  if ((rc = hf__stepper_rhs(st, t + h, st->ytmp, k[3]))) return rc;
  for (size_t i = 0; i < n; i++)
    ynew[i] = y[i] + h / 6.0 * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
  *err = 0.0;
  return HF_OK;
}

/* Dormand & Prince (1980) 5(4), with the first-same-as-last property. */
static const double dp_c[7] = {0.0, 1.0 / 5, 3.0 / 10, 4.0 / 5, 8.0 / 9, 1.0, 1.0};
static const double dp_a[7][6] = {
    {0},
    {1.0 / 5},
    {3.0 / 40, 9.0 / 40},
    {44.0 / 45, -56.0 / 15, 32.0 / 9},
    {19372.0 / 6561, -25360.0 / 2187, 64448.0 / 6561, -212.0 / 729},
    {9017.0 / 3168, -355.0 / 33, 46732.0 / 5247, 49.0 / 176, -5103.0 / 18656},
    {35.0 / 384, 0.0, 500.0 / 1113, 125.0 / 192, -2187.0 / 6784, 11.0 / 84}};
/* b - b*: the difference of the 5th- and the embedded 4th-order weights. */
static const double dp_e[7] = {71.0 / 57600, 0.0, -71.0 / 16695, 71.0 / 1920,
                               -17253.0 / 339200, 22.0 / 525, -1.0 / 40};

static int dopri5_trial(hf_stepper *st, double t, const double *y, double h, double *ynew,
                        double *err) {
  const size_t n = st->n3;
  double *const *k = st->k;
  int rc;
  for (int s = 1; s < 6; s++) {
    combine(n, y, h, s, dp_a[s], k, st->ytmp);
    if ((rc = hf__stepper_rhs(st, t + dp_c[s] * h, st->ytmp, k[s]))) return rc;
  }
  combine(n, y, h, 6, dp_a[6], k, ynew);
  if ((rc = hf__stepper_rhs(st, t + h, ynew, st->k_last))) return rc;
  for (size_t i = 0; i < n; i++) {
    double e = dp_e[6] * st->k_last[i];
    for (int j = 0; j < 6; j++) e += dp_e[j] * k[j][i];
    st->ytmp[i] = h * e;
  }
  return hf__step_error(st, st->ytmp, y, ynew, err);
}

/* Dormand & Prince's continuous extension of order 4 (Hairer, Norsett & Wanner
 * I, II.6; Shampine 1986): the cubic Hermite interpolant plus
 * theta^2 (1 - theta)^2 h sum_i dp_d[i] k_i, over the stages of the accepted
 * step (k_7 = y'(t + h)). tests/test_steppers.c measures its order at the
 * step midpoints. */
static const double dp_d[7] = {-12715105075.0 / 11282082432.0, 0.0, 87487479700.0 / 32700410799.0,
                               -10690763975.0 / 1880347072.0, 701980252875.0 / 199316789632.0,
                               -1453857185.0 / 822651844.0, 69997945.0 / 29380423.0};

/* Valid right after the accepted trial: the FSAL swap left k[1..5] alone and
 * moved k_1 = f0 and k_7 = f1 out of them, so they come as arguments. */
static void dopri5_dense_r5(const hf_stepper *st, double h, const double *f0, const double *f1, double *r5) {
  for (size_t i = 0; i < st->n3; i++) {
    double s = dp_d[0] * f0[i] + dp_d[6] * f1[i];
    for (int j = 2; j < 6; j++) s += dp_d[j] * st->k[j][i];
    r5[i] = h * s;
  }
}

const hf__stepper_ops hf__euler_ops = {"euler", 1, 0, euler_trial, 0, 0, NULL};
const hf__stepper_ops hf__rk4_ops = {"rk4", 4, 0, rk4_trial, 0, 0, NULL};
const hf__stepper_ops hf__dopri5_ops = {"dopri5", 5, 1, dopri5_trial, 1, 0, dopri5_dense_r5};
