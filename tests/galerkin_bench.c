/* Benchmark (not part of the library): multipole mobility of a bent 8-bead
 * fibre (gap 0.1 radii) vs one dense LU of the same size, one thread.
 * Usage: galerkin_bench [L] [n] [reps] */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>
#include <lapacke.h>
#include "internal/galerkin.h"

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

int main(int argc, char **argv) {
  int L = argc > 1 ? atoi(argv[1]) : 3;
  size_t n = argc > 2 ? (size_t)atoi(argv[2]) : 8;
  int reps = argc > 3 ? atoi(argv[3]) : 300;
  hf__mp *mp;
  if (hf__mp_create(&mp, L)) return 1;
  double *x = malloc(sizeof(double) * 3 * n), *f = malloc(sizeof(double) * 3 * n), *u = malloc(sizeof(double) * 3 * n);
  double *M = malloc(sizeof(double) * 36 * n * n);
  for (size_t i = 0; i < n; ++i) { /* gently bent chain, bond 2.1 */
    double t = 0.3 * i;
    x[3 * i] = 2.1 * i * cos(0.1 * t);
    x[3 * i + 1] = 0.4 * sin(t) * i;
    x[3 * i + 2] = 0.1 * i * i;
    f[3 * i] = 0.1; f[3 * i + 1] = -0.2; f[3 * i + 2] = 1.0;
  }
  /* make bonds exactly >= 2.1 by rescaling successive differences */
  for (size_t i = 1; i < n; ++i) {
    double d[3], r = 0;
    for (int k = 0; k < 3; ++k) { d[k] = x[3 * i + k] - x[3 * (i - 1) + k]; r += d[k] * d[k]; }
    r = sqrt(r);
    for (int k = 0; k < 3; ++k) x[3 * i + k] = x[3 * (i - 1) + k] + 2.1 * d[k] / r;
  }
  double best[3] = {1e9, 1e9, 1e9};
  for (int r = 0; r < reps; ++r) {
    for (size_t i = 0; i < 3 * n; ++i) x[i] *= 1.0 + 1e-12; /* new distances: no cache hits */
    double t0 = now();
    int st = hf__mp_apply(mp, n, x, f, u);
    double t1 = now();
    st |= hf__mp_translational(mp, n, x, M);
    double t2 = now();
    st |= hf__mp_grand(mp, n, x, M);
    double t3 = now();
    if (st) { printf("error %d: %s\n", st, hf__mp_message(mp)); return 1; }
    if (t1 - t0 < best[0]) best[0] = t1 - t0;
    if (t2 - t1 < best[1]) best[1] = t2 - t1;
    if (t3 - t2 < best[2]) best[2] = t3 - t2;
  }
  /* dense LU of the same size (N * 3L(L+2)) */
  const size_t nt = n * hf__mp_nunk(L);
  double *A = malloc(sizeof(double) * nt * nt), *B = malloc(sizeof(double) * nt * nt);
  lapack_int *ip = malloc(sizeof(lapack_int) * nt);
  srand(1);
  for (size_t i = 0; i < nt * nt; ++i) B[i] = (double)rand() / RAND_MAX;
  for (size_t i = 0; i < nt; ++i) B[i * nt + i] += (double)nt;
  double blu = 1e9, bch = 1e9;
  for (int r = 0; r < (reps < 50 ? reps : 50); ++r) {
    for (size_t i = 0; i < nt * nt; ++i) A[i] = B[i];
    double t0 = now();
    LAPACKE_dgetrf_work(LAPACK_COL_MAJOR, (lapack_int)nt, (lapack_int)nt, A, (lapack_int)nt, ip);
    double t1 = now();
    if (t1 - t0 < blu) blu = t1 - t0;
    for (size_t i = 0; i < nt * nt; ++i) A[i] = B[i] + B[(i % nt) * nt + i / nt];
    t0 = now();
    LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)nt, A, (lapack_int)nt);
    t1 = now();
    if (t1 - t0 < bch) bch = t1 - t0;
  }
  printf("L=%d n=%zu unknowns=%zu: apply %.1f us, translational %.1f us, grand %.1f us; "
         "dense LU (dgetrf %zu) %.1f us, Cholesky %.1f us\n",
         L, n, nt, 1e6 * best[0], 1e6 * best[1], 1e6 * best[2], nt, 1e6 * blu, 1e6 * bch);
  hf__mp_destroy(mp);
  free(x); free(f); free(u); free(M); free(A); free(B); free(ip);
  return 0;
}
