/* Benchmark (not a test): the Galerkin <-> Laplace maps of galerkin_far.c per
 * sphere: creation time, flops and CPU time of one source plus one target
 * call, and for comparison one m2l of the four expansions (order ps -> pt).
 * Usage: galerkin_far_bench [Lmin [Lmax [spheres]]] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "internal/galerkin.h"
#include "internal/galerkin_far.h"
#include "internal/laplace.h"
#include "bench_clock.h"

static double urand(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) * (1.0 / 9007199254740992.0);
}

int main(int argc, char **argv) {
  const int L0 = argc > 1 ? atoi(argv[1]) : 1, L1 = argc > 2 ? atoi(argv[2]) : 6;
  const size_t n = argc > 3 ? (size_t)atol(argv[3]) : 2000;
  printf("%3s %4s %4s %10s %10s %10s %12s %12s %12s\n", "L", "ps", "pt", "create_ms", "flops", "dense_flops", "src+tgt_us",
         "Mflop/s", "m2l_us");
  for (int L = L0; L <= L1; ++L) {
    hf__gfar *g = NULL;
    double t0 = now();
    if (hf__gfar_create(&g, L)) return 1;
    const double tc = now() - t0;
    const int ps = hf__gfar_ps(g), pt = hf__gfar_pt(g);
    const size_t nl = hf__mp_nunk(L), ns = hf__lap_ncoef(ps), nt = hf__lap_ncoef(pt);
    double *c = malloc(sizeof(double) * nl * n), *C = malloc(sizeof(double) * 3 * n), *M = malloc(sizeof(double) * 4 * ns),
           *Lc = malloc(sizeof(double) * 4 * nt), *t = calloc(nl, sizeof(double));
    if (!c || !C || !M || !Lc || !t) return 1;
    unsigned long long s = 7;
    for (size_t i = 0; i < nl * n; ++i) c[i] = 2 * urand(&s) - 1;
    for (size_t i = 0; i < 3 * n; ++i) C[i] = 100 * urand(&s);
    for (size_t i = 0; i < 4 * nt; ++i) Lc[i] = 2 * urand(&s) - 1;
    double best = 1e30, sink = 0;
    for (int rep = 0; rep < 5; ++rep) {
      t0 = now();
      for (size_t i = 0; i < n; ++i) {
        hf__gfar_source(g, c + i * nl, C + 3 * i, M);
        Lc[i % (4 * nt)] += 1e-3 * M[i % (4 * ns)]; /* keep the source live */
        hf__gfar_target(g, Lc, C + 3 * i, t);
      }
      best = fmin(best, (now() - t0) / (double)n);
    }
    for (size_t i = 0; i < nl; ++i) sink += t[i];
    /* one m2l of the four expansions, for scale */
    double bm = 1e30;
    const size_t nm = n / 10 + 1;
    for (int rep = 0; rep < 3; ++rep) {
      t0 = now();
      for (size_t i = 0; i < nm; ++i) {
        const double d[3] = {3.0 + C[3 * i] * 1e-3, -2.0, 1.5};
        hf__lap_m2l(ps, pt, 4, M, d, Lc);
      }
      bm = fmin(bm, (now() - t0) / (double)nm);
    }
    for (size_t i = 0; i < 4 * nt; ++i) sink += 1e-300 * Lc[i];
    const size_t fl = hf__gfar_flops(g), dense = 2 * 4 * (ns + nt) * nl;
    printf("%3d %4d %4d %10.2f %10zu %10zu %12.3f %12.0f %12.3f%s\n", L, ps, pt, 1e3 * tc, fl, dense, 1e6 * best,
           1e-6 * (double)fl / best, 1e6 * bm, sink == 12345.0 ? "!" : "");
    free(c);
    free(C);
    free(M);
    free(Lc);
    free(t);
    hf__gfar_destroy(g);
  }
  return 0;
}
