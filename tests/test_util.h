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

/* |a - b| <= tol, with a message naming the values. */
#define assert_close(a, b, tol)                                                               \
  do {                                                                                        \
    double _a = (a), _b = (b), _t = (tol);                                                    \
    if (!(fabs(_a - _b) <= _t))                                                               \
      fail_msg("%s = %.17g, %s = %.17g, |diff| = %.3g > %.3g", #a, _a, #b, _b, fabs(_a - _b), _t); \
  } while (0)

#endif
