/* Benchmark (not a test): the matrix-free engine's far field through the FMM
 * against every pair exactly, side by side in one run, on clouds of
 * four-bead fibers (mean spacing 3 d), L as given, lubrication on (the
 * corrections Delta of lib/mobility/multipole.c's cut-off at L = 3).
 * For each M: one Galerkin product (random densities) and one torque-free
 * apply, exact far field against the FMM, for each one tolerance tau as the
 * library ties it (lib/mobility/multipole.c): Krylov residual tau/10, far
 * field HF__MF_FAR_PER_SOLVER times that.
 * Usage: matfree_far_bench L exact_max M1 [M2 ...]
 *   exact_max: largest M run with the exact far field too (reference). */
#include <math.h>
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

static double rel_err(size_t len, const double *a, const double *ref) {
  double e = 0.0, s = 0.0;
  for (size_t i = 0; i < len; ++i) {
    e += (a[i] - ref[i]) * (a[i] - ref[i]);
    s += ref[i] * ref[i];
  }
  return sqrt(e / s);
}

int main(int argc, char **argv) {
  if (argc < 4) {
    fprintf(stderr, "usage: matfree_far_bench L exact_max M1 [M2 ...]\n");
    return 2;
  }
  const int L = atoi(argv[1]);
  const size_t exact_max = (size_t)atol(argv[2]);
  const double tols[] = {1e-4, 1e-6, 1e-8};
  const int ntol = 3;
  hf__mp *mp = NULL;
  if (hf__mp_create(&mp, L)) return 1;
  const double smax = L == 3 ? 8.05 : 6.0;
  printf("L = %d, lubrication cut-off %.2f radii; CPU seconds, one thread\n", L, smax);
  printf("%6s %8s %4s %10s %9s %10s %10s %5s %10s %10s %8s\n", "M", "tau", "p", "near", "M2L", "prod_s",
         "prod_err", "iter", "apply_s", "u_err", "MB");
  for (int k = 3; k < argc; ++k) {
    const size_t n = (size_t)atol(argv[k]) / 4 * 4, len = n * hf__mp_nunk(L);
    double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u),
           *uref = malloc(3 * n * sizeof *uref), *c = malloc(len * sizeof *c), *t = malloc(len * sizeof *t),
           *tref = malloc(len * sizeof *tref);
    if (!x || !f || !u || !uref || !c || !t || !tref || fiber_cloud(n / 4, 0.2, 1000 + n, x)) return 1;
    uint64_t s = 17;
    for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * fc_rand(&s) - 1.0 - (i % 3 == 2);
    for (size_t i = 0; i < len; ++i) c[i] = 2.0 * fc_rand(&s) - 1.0;
    lub l = {0};
    if (lub_pairs(mp, n, x, smax, &l)) return 1;
    const int have_ref = n <= exact_max;
    if (have_ref) { /* reference: every pair exactly, tight solve */
      hf__mf *mf = NULL;
      if (hf__mf_create(&mf, L) || hf__mf_set_far(mf, HF__MF_FAR_EXACT, 0.0) || hf__mf_set_tolerance(mf, 1e-11))
        return 1;
      double t0 = now();
      if (hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d) || hf__mf_galerkin_apply(mf, c, tref)) return 1;
      double t1 = now();
      if (hf__mf_galerkin_apply(mf, c, tref)) return 1;
      double t2 = now();
      if (hf__mf_apply(mf, f, uref)) {
        printf("exact apply: %s\n", hf__mf_message(mf));
        return 1;
      }
      double t3 = now();
      printf("%6zu %8s %4s %10zu %9s %10.4f %10s %5d %10.3f %10s %8.1f   (prepare %.3f s)\n", n, "exact", "-",
             hf__mf_near_pairs(mf), "-", t2 - t1, "-", hf__mf_iterations(mf), t3 - t2, "-",
             (double)hf__mf_bytes(mf) / 1048576.0, t1 - t0 - (t2 - t1));
      hf__mf_destroy(mf);
    }
    for (int q = 0; q < ntol; ++q) {
      hf__mf *mf = NULL;
      if (hf__mf_create(&mf, L) || hf__mf_set_far(mf, HF__MF_FAR_FMM, 0.0) || hf__mf_set_tolerance(mf, 0.1 * tols[q]))
        return 1;
      double t0 = now();
      if (hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d)) {
        printf("prepare: %s\n", hf__mf_message(mf));
        return 1;
      }
      if (hf__mf_galerkin_apply(mf, c, t)) return 1; /* first touch of the buffers: part of the set-up */
      double t1 = now();
      if (hf__mf_galerkin_apply(mf, c, t)) return 1;
      double t2 = now();
      if (hf__mf_apply(mf, f, u)) {
        printf("apply: %s\n", hf__mf_message(mf));
        return 1;
      }
      double t3 = now();
      char pe[32] = "-", ue[32] = "-";
      if (have_ref) {
        snprintf(pe, sizeof pe, "%.2e", rel_err(len, t, tref));
        snprintf(ue, sizeof ue, "%.2e", rel_err(3 * n, u, uref));
      }
      printf("%6zu %8.0e %4d %10zu %9zu %10.4f %10s %5d %10.3f %10s %8.1f   (prepare %.3f s)\n", n, tols[q],
             hf__mf_far_order(mf), hf__mf_near_pairs(mf), hf__mf_far_m2l(mf), t2 - t1, pe, hf__mf_iterations(mf),
             t3 - t2, ue, (double)hf__mf_bytes(mf) / 1048576.0, t1 - t0);
      fflush(stdout);
      hf__mf_destroy(mf);
    }
    lub_free(&l);
    free(x);
    free(f);
    free(u);
    free(uref);
    free(c);
    free(t);
    free(tref);
  }
  printf("peak RSS %.0f MB\n", rss_mb());
  hf__mp_destroy(mp);
  return 0;
}
