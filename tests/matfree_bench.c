/* Benchmark (not a test): the matrix-free multipole engine against the dense
 * path, side by side in one run, on clouds of four-bead fibers (mean spacing
 * 3 d), torque-free velocities, lubrication off and on (the same corrections
 * Delta for both: exact minus order-L pair resistance below the cut-off).
 * Dense: hf__mp_apply (no lubrication) or hf__mp_grand + one LU of
 * (I + M_L Delta) (lubrication), as lib/mobility/multipole.c does.
 * Usage: matfree_bench L tol dense_max M1 [M2 ...]  (dense skipped above dense_max;
 * tol 0: the default solver tolerance) */
#include <lapacke.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "fiber_cloud.h"
#include "matfree_ref.h"
#include "internal/galerkin.h"
#include "internal/jeffrey_onishi.h"
#include "internal/matfree.h"
#include "bench_clock.h"

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: matfree_bench L tol dense_max M1 [M2 ...]\n");
    return 2;
  }
  const int L = atoi(argv[1]);
  const double tol = atof(argv[2]) > 0 ? atof(argv[2]) : HF__MF_TOL;
  const size_t dense_max = (size_t)atol(argv[3]);
  hf__mp *mp = NULL;
  hf__mf *mf = NULL;
  if (hf__mp_create(&mp, L) || hf__mf_create(&mf, L) || hf__mf_set_tolerance(mf, tol)) return 1;
  const double smax = L == 3 ? 8.05 : 6.0; /* L = 3: the default tolerance's cut-off (docs/multipole.md) */
  printf("L = %d, lubrication cut-off %.2f radii, solver tolerance %.0e\n", L, smax, tol);
  printf("%6s %4s %10s %10s %10s %5s %10s %5s %10s %9s %9s %7s %6s\n", "M", "lub", "dense_s", "mf_prep_s", "mf_apply_s",
         "iter", "warm_s", "iter", "rel_err", "dense_MB", "mf_MB", "speedup", "stored");
  for (int k = 4; k < argc; ++k) {
    const size_t n = (size_t)atol(argv[k]) / 4 * 4, nt = n * hf__mp_nunk(L);
    double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u),
           *ref = malloc(3 * n * sizeof *ref);
    if (!x || !f || !u || !ref || fiber_cloud(n / 4, 0.2, 1000 + n, x)) return 1;
    uint64_t s = 17;
    for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * fc_rand(&s) - 1.0 - (i % 3 == 2);
    lub l = {0};
    if (lub_pairs(mp, n, x, smax, &l)) return 1;
    for (int lb = 0; lb <= 1; ++lb) {
      const size_t np = lb ? l.n : 0;
      hf__mf_reset(mf);
      double t0 = now();
      if (hf__mf_prepare(mf, n, x, np, l.i, l.j, l.d)) {
        printf("prepare: %s\n", hf__mf_message(mf));
        return 1;
      }
      double t1 = now();
      if (hf__mf_apply(mf, f, u)) {
        printf("apply: %s\n", hf__mf_message(mf));
        return 1;
      }
      double t2 = now();
      const int it = hf__mf_iterations(mf);
      for (size_t i = 0; i < 3 * n; ++i) f[i] *= 1.0 + 1e-3 * sin((double)i); /* a stepper's next call */
      double t3 = now();
      if (hf__mf_apply(mf, f, u)) return 1;
      double t4 = now();
      const int itw = hf__mf_iterations(mf);
      double td = -1.0, err = -1.0;
      if (n <= dense_max) {
        double t5 = now();
        int st = lb ? dense_lub(mp, n, x, &l, f, ref) : hf__mp_apply(mp, n, x, f, ref);
        td = now() - t5;
        if (st) return 1;
        double e = 0.0, sc = 0.0;
        for (size_t i = 0; i < 3 * n; ++i) {
          e = fmax(e, fabs(u[i] - ref[i]));
          sc = fmax(sc, fabs(ref[i]));
        }
        err = e / sc;
      }
      if (lb == 0 && hf__mf_stored(mf)) { /* one Galerkin product alone, per pair */
        const size_t len = n * hf__mp_nunk(L);
        double *c = malloc(2 * len * sizeof *c);
        if (!c) return 1;
        for (size_t i = 0; i < len; ++i) c[i] = sin(0.1 * (double)i);
        double t6 = now();
        for (int r = 0; r < 10; ++r) hf__mf_galerkin_apply(mf, c, c + len);
        printf("  (one Galerkin product: %.3f s, %.2f us a pair)\n", (now() - t6) / 10,
               1e6 * (now() - t6) / 10 / (0.5 * (double)n * (double)(n - 1)));
        free(c);
      }
      const double dmb = (8.0 * nt * nt + 8.0 * 72 * n * n + (lb ? 8.0 * 3 * 36 * n * n : 0)) / 1048576.0;
      printf("%6zu %4d %10.4f %10.4f %10.4f %5d %10.4f %5d %10.2e %9.1f %9.1f %7.1f %6d\n", n, lb, td, t1 - t0,
             t2 - t1, it, t4 - t3, itw, err, dmb, (double)hf__mf_bytes(mf) / 1048576.0,
             td > 0 ? td / (t2 - t0) : 0.0, hf__mf_stored(mf));
      fflush(stdout);
    }
    lub_free(&l);
    free(x);
    free(f);
    free(u);
    free(ref);
  }
  printf("peak RSS %.0f MB\n", rss_mb());
  hf__mf_destroy(mf);
  hf__mp_destroy(mp);
  return 0;
}
