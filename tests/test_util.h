/* Small helpers shared by the tests. */
#ifndef HF_TEST_UTIL_H
#define HF_TEST_UTIL_H

#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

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

#endif
