/* Small helpers shared by the tests. */
#ifndef HF_TEST_UTIL_H
#define HF_TEST_UTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "hydrofiber.h"

#define T_PI 3.14159265358979323846

/* Deterministic uniform numbers in [0, 1) (xorshift64*). */
static inline double t_rand(uint64_t *s) {
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return (double)((*s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

/* Cholesky in place (lower); returns 0 if the matrix is not positive definite. */
static inline int t_cholesky(double *A, size_t n) {
  for (size_t j = 0; j < n; j++) {
    double d = A[j * n + j];
    for (size_t k = 0; k < j; k++) d -= A[j * n + k] * A[j * n + k];
    if (!(d > 0.0)) return 0;
    d = sqrt(d);
    A[j * n + j] = d;
    for (size_t i = j + 1; i < n; i++) {
      double s = A[i * n + j];
      for (size_t k = 0; k < j; k++) s -= A[i * n + k] * A[j * n + k];
      A[i * n + j] = s / d;
    }
  }
  return 1;
}

/* |a - b| <= tol, with a message naming the values. */
#define assert_close(a, b, tol)                                                               \
  do {                                                                                        \
    double _a = (a), _b = (b), _t = (tol);                                                    \
    if (!(fabs(_a - _b) <= _t))                                                               \
      fail_msg("%s = %.17g, %s = %.17g, |diff| = %.3g > %.3g", #a, _a, #b, _b, fabs(_a - _b), _t); \
  } while (0)

/* The paper's material in its units (d = 1; N m g = 1 for fibers of N = 4
 * beads): FENE bonds k = 14.544, l0 = 1.01, window 0.01; bending A = 0.91809;
 * gravity 1/4 per bead along -z. */
static inline void t_paper_material(hf_system *sys) {
  const double g[3] = {0, 0, -0.25};
  assert_int_equal(hf_system_add_fene(sys, 14.544, 1.01, 0.01), HF_OK);
  assert_int_equal(hf_system_add_bending(sys, 0.91809, 1.01), HF_OK);
  assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
}

/* Straight fibers of the paper's material (4 beads, bonds 1.01, polar angle
 * theta_deg from z, phi = 0), centred at the origin and, unless dy = 0, at
 * (0, dy, 0). */
static inline hf_system *t_paper_pair(double dy, double theta_deg) {
  hf_system *sys;
  const double c1[3] = {0, 0, 0}, c2[3] = {0, dy, 0}, th = theta_deg * T_PI / 180;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_straight_fiber(sys, c1, th, 0, 4, 1.01), HF_OK);
  if (dy != 0.0) assert_int_equal(hf_system_add_straight_fiber(sys, c2, th, 0, 4, 1.01), HF_OK);
  t_paper_material(sys);
  return sys;
}

/* A force field with a known motion under the identity mobility (free
 * draining, a = 1, eta = 1/(6 pi); or any a with eta = 1/(6 pi a)): rotation
 * about z at rate w and decay of z at rate lam. ud points to a t_spin. */
typedef struct t_spin {
  double w, lam;
} t_spin;
static inline int t_spin_field(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t;
  const t_spin *s = ud;
  for (size_t i = 0; i < n; i++) {
    f[3 * i] += -s->w * x[3 * i + 1];
    f[3 * i + 1] += s->w * x[3 * i];
    f[3 * i + 2] += -s->lam * x[3 * i + 2];
  }
  return 0;
}

#endif
