/* Random clouds of straight four-bead fibers for the matrix-free tests and
 * benchmark: bond 2.02 radii (the paper's l0 = 1.01 d), random centres in a
 * cube sized for a mean bead spacing of about 3 d (6 radii), random
 * orientations, beads of different fibers at least 2 + gap apart. */
#ifndef HF_TEST_FIBER_CLOUD_H
#define HF_TEST_FIBER_CLOUD_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>

static inline double fc_rand(uint64_t *s) {
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return (double)((*s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

/* x[12 nf]; returns 0 on success, -1 if no placement was found. */
static inline int fiber_cloud(size_t nf, double gap, uint64_t seed, double *x) {
  uint64_t s = seed;
  const double side = cbrt(216.0 * 4.0 * (double)nf);
  for (size_t f = 0; f < nf; ++f) {
    for (int tries = 0;; ++tries) {
      if (tries > 100000) return -1;
      double c[3], e[3], n2;
      for (int k = 0; k < 3; ++k) c[k] = side * fc_rand(&s);
      do {
        n2 = 0.0;
        for (int k = 0; k < 3; ++k) {
          e[k] = 2.0 * fc_rand(&s) - 1.0;
          n2 += e[k] * e[k];
        }
      } while (n2 > 1.0 || n2 < 1e-3);
      for (int k = 0; k < 3; ++k) e[k] /= sqrt(n2);
      double *xf = x + 12 * f;
      for (int b = 0; b < 4; ++b)
        for (int k = 0; k < 3; ++k) xf[3 * b + k] = c[k] + (b - 1.5) * 2.02 * e[k];
      int ok = 1;
      for (size_t g = 0; g < f && ok; ++g)
        for (int a = 0; a < 4 && ok; ++a)
          for (int b = 0; b < 4 && ok; ++b) {
            const double *p = xf + 3 * a, *q = x + 12 * g + 3 * b;
            const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2]);
            ok = d2 >= (2.0 + gap) * (2.0 + gap);
          }
      if (ok) break;
    }
  }
  return 0;
}

#endif
