/* Benchmark (not a test) of the Laplace fast multipole method
 * (lib/multipole/laplace.c, docs/laplace-fmm.md): uniform ball points of mean
 * spacing 6, rad 1, source order 4, target order 6, nv 4 expansions, for
 * several n, p and theta. Prints plan and eval times, near pairs, far pairs
 * and translations, and the far field's error against the exact direct sum
 * of point-to-point m2l over the far partners (on a sample of targets: the
 * value and gradient of each local expansion at the 6 axis points of the
 * target's sphere; max and rms over them, relative to the largest); at
 * theta 0.5 (n <= 4096) also the eval with the direct O(p^4) M2L and its
 * difference. Times are CPU times (the machine may be shared).
 *
 *   laplace_bench [leaf [sample [n1 n2 ...]]]   (defaults 8, 256, 1024 4096 16384)
 * Run with OPENBLAS_NUM_THREADS=1. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hydrofiber/common.h"
#include "internal/laplace.h"
#include "bench_clock.h"

static double urand(uint64_t *s) {
  *s ^= *s >> 12;
  *s ^= *s << 25;
  *s ^= *s >> 27;
  return (double)((*s * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

#define NTH 3
static const double thetas[NTH] = {0.4, 0.5, 0.6};
static const int orders[3] = {8, 12, 16};

int main(int argc, char **argv) {
  const size_t leaf = argc > 1 ? (size_t)atol(argv[1]) : 8;
  const size_t sample = argc > 2 ? (size_t)atol(argv[2]) : 256;
  size_t ns_list[16] = {1024, 4096, 16384}, nn = 3;
  if (argc > 3) {
    nn = 0;
    for (int a = 3; a < argc && nn < 16; ++a) ns_list[nn++] = (size_t)atol(argv[a]);
  }
  const int ps = 4, pt = 6, nv = 4;
  const double rad = 1.0;
  const size_t cs = (size_t)nv * hf__lap_ncoef(ps), ct = (size_t)nv * hf__lap_ncoef(pt);
  printf("# laplace_bench: ps %d pt %d nv %d rad %g leaf %zu, spacing 6 (uniform ball)\n", ps, pt, nv, rad, leaf);
  printf("| n | p | theta | plan s | eval s | eval s, direct M2L | near pairs | far pairs cc/cp/pp | M2L | cells | MB | max rel err | rms rel err | targets checked |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (size_t t = 0; t < nn; ++t) {
    const size_t n = ns_list[t];
    uint64_t s = 12345 + n;
    const double R = 6.0 * cbrt(3.0 * (double)n / (4.0 * 3.14159265358979323846));
    double *x = malloc(3 * n * sizeof *x), *src = malloc(n * cs * sizeof *src), *tgt = malloc(n * ct * sizeof *tgt);
    if (!x || !src || !tgt) return 1;
    for (size_t i = 0; i < n; ++i) {
      double y[3];
      do {
        for (int k = 0; k < 3; ++k) y[k] = (2.0 * urand(&s) - 1.0) * R;
      } while (y[0] * y[0] + y[1] * y[1] + y[2] * y[2] > R * R);
      memcpy(x + 3 * i, y, sizeof y);
    }
    /* source multipoles of the size of charges within rad of the point:
     * coefficient (n, m) random in [-1, 1] / (n + m)! (laplace.c's normalisation) */
    for (size_t i = 0; i < n * (size_t)nv; ++i)
      for (int q = 0; q <= ps; ++q)
        for (int mm = 0; mm <= q; ++mm) {
          double fct = 1.0;
          for (int k = 2; k <= q + mm; ++k) fct *= k;
          double *c = src + i * hf__lap_ncoef(ps) + (size_t)q * (size_t)q + (mm ? (size_t)(2 * mm - 1) : 0);
          c[0] = (2.0 * urand(&s) - 1.0) / fct;
          if (mm) c[1] = (2.0 * urand(&s) - 1.0) / fct;
        }
    /* the reference of the sampled targets for the three thetas in one pass */
    const size_t m = sample < n ? sample : n, stride = n / m;
    double *ref = calloc(NTH * m * ct, sizeof *ref), *one = malloc(ct * sizeof *one);
    if (!ref || !one) return 1;
    const double tr0 = now();
    for (size_t a = 0; a < m; ++a) {
      const size_t i = a * stride;
      for (size_t j = 0; j < n; ++j) {
        if (j == i) continue;
        const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
        const double D = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        if (2.0 * rad > thetas[NTH - 1] * D) continue; /* near for every theta */
        memset(one, 0, ct * sizeof *one);
        hf__lap_m2l(ps, pt, nv, src + j * cs, d, one);
        for (int h = 0; h < NTH; ++h)
          if (!(2.0 * rad > thetas[h] * D))
            for (size_t k = 0; k < ct; ++k) ref[(h * m + a) * ct + k] += one[k];
      }
    }
    fprintf(stderr, "n %zu: reference of %zu targets in %.2f s\n", n, m, now() - tr0);
    hf__fmm *f = NULL;
    if (hf__fmm_create(&f)) return 1;
    for (int q = 0; q < 3; ++q)
      for (int h = 0; h < NTH; ++h) {
        const int p = orders[q];
        const double t0 = now();
        if (hf__fmm_plan(f, n, x, rad, ps, pt, p, thetas[h], nv, leaf)) {
          fprintf(stderr, "plan: %s\n", hf__fmm_message(f));
          return 1;
        }
        const double t1 = now();
        hf__fmm_eval(f, src, tgt);
        const double t2 = now();
        hf__fmm_eval(f, src, tgt);
        const double t3 = now();
        const double te = fmin(t2 - t1, t3 - t2);
        char direct[32] = "-"; /* the direct O(p^4) M2L, at theta 0.5 up to n 4096 */
        if (h == 1 && n <= 4096) {
          double *tg2 = malloc(n * ct * sizeof *tg2);
          if (!tg2) return 1;
          hf__fmm_set_rotation(f, 0);
          const double t4 = now();
          hf__fmm_eval(f, src, tg2);
          const double t5 = now();
          hf__fmm_set_rotation(f, 1);
          double dd = 0.0, dr = 0.0;
          for (size_t k = 0; k < n * ct; ++k) {
            dd = fmax(dd, fabs(tg2[k] - tgt[k]));
            dr = fmax(dr, fabs(tgt[k]));
          }
          snprintf(direct, sizeof direct, "%.3f (diff %.0e)", t5 - t4, dd / dr);
          free(tg2);
        }
        /* the far field (value and gradient) on the sphere of radius rad about
         * each sampled target, at its 6 axis points, of every expansion */
        double emax = 0.0, rmax = 0.0, e2 = 0.0, r2 = 0.0;
        for (size_t a = 0; a < m; ++a)
          for (int v = 0; v < nv; ++v) {
            const size_t o = (size_t)v * hf__lap_ncoef(pt);
            const double *r = ref + (h * m + a) * ct + o, *u = tgt + a * stride * ct + o;
            for (int e = 0; e < 6; ++e) {
              double z[3] = {0, 0, 0}, fr = 0.0, gr[3] = {0, 0, 0}, fu = 0.0, gu[3] = {0, 0, 0};
              z[e / 2] = (e & 1) ? -rad : rad;
              hf__lap_l2p(pt, r, z, &fr, gr);
              hf__lap_l2p(pt, u, z, &fu, gu);
              const double dv[4] = {fu - fr, gu[0] - gr[0], gu[1] - gr[1], gu[2] - gr[2]}, rv[4] = {fr, gr[0], gr[1], gr[2]};
              for (int k = 0; k < 4; ++k) {
                emax = fmax(emax, fabs(dv[k]));
                rmax = fmax(rmax, fabs(rv[k]));
                e2 += dv[k] * dv[k];
                r2 += rv[k] * rv[k];
              }
            }
          }
        size_t cc, cp, pp;
        hf__fmm_far_counts(f, &cc, &cp, &pp);
        printf("| %zu | %d | %.1f | %.3f | %.3f | %s | %zu | %zu/%zu/%zu | %zu | %zu | %.1f | %.2e | %.2e | %zu |\n", n, p,
               thetas[h], t1 - t0, te, direct, hf__fmm_near(f, NULL, NULL), cc, cp, pp, hf__fmm_m2l_count(f),
               hf__fmm_cells(f), hf__fmm_bytes(f) / 1e6, emax / rmax, sqrt(e2 / r2), m);
        fflush(stdout);
      }
    hf__fmm_destroy(f);
    free(ref);
    free(one);
    free(x);
    free(src);
    free(tgt);
  }
  return 0;
}
