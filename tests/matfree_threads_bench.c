/* Benchmark (not a test): the matrix-free engine on 1 thread against T threads,
 * wall clock, on clouds of four-bead fibers (mean spacing 3 d, as
 * matfree_bench), L = 3 with the lubrication corrections of the default
 * tolerance's cut-off. Each repetition prepares the configuration from scratch
 * (pair data, clusters, factors) and applies cold (no warm start); the thread
 * counts alternate within a repetition so that both see the same machine load.
 * Prints per thread count the best, median and worst of prepare, apply and
 * their sum, the ratio of the best sums, and checks that the velocities are
 * bit for bit equal. Usage: matfree_threads_bench T reps M1 [M2 ...] */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fiber_cloud.h"
#include "matfree_ref.h"
#include "internal/galerkin.h"
#include "internal/jeffrey_onishi.h"
#include "internal/matfree.h"

static double wall(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t); /* wall: threads are what is measured */
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

enum { MAXREP = 32 };

int main(int argc, char **argv) {
  if (argc < 4) {
    fprintf(stderr, "usage: matfree_threads_bench T reps M1 [M2 ...]\n");
    return 2;
  }
  const int T = atoi(argv[1]), reps = atoi(argv[2]);
  if (T < 2 || reps < 1 || reps > MAXREP) return 2;
  hf__mp *mp = NULL;
  hf__mf *mf = NULL;
  if (hf__mp_create(&mp, 3) || hf__mf_create(&mf, 3)) return 1;
  printf("L = 3, lubrication cut-off 8.05 radii, %d repetitions, wall seconds: best / median / worst\n", reps);
  printf("%6s %7s %26s %26s %26s %5s %9s %9s\n", "M", "threads", "prepare", "apply", "prepare+apply", "iter",
         "speedup", "same_bits");
  for (int k = 3; k < argc; ++k) {
    const size_t n = (size_t)atol(argv[k]) / 4 * 4;
    double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u[2];
    u[0] = malloc(3 * n * sizeof *u[0]);
    u[1] = malloc(3 * n * sizeof *u[1]);
    if (!x || !f || !u[0] || !u[1] || fiber_cloud(n / 4, 0.2, 1000 + n, x)) return 1;
    uint64_t s = 17;
    for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * fc_rand(&s) - 1.0 - (i % 3 == 2);
    lub l = {0};
    if (lub_pairs(mp, n, x, 8.05, &l)) return 1;
    double tp[2][MAXREP], ta[2][MAXREP], tt[2][MAXREP];
    int iters[2] = {0, 0}, same = 1;
    for (int r = 0; r < reps; ++r)
      for (int c = 0; c < 2; ++c) {
        const int th = (r % 2 == 0) == (c == 0) ? 1 : T; /* alternate which count goes first */
        const int slot = th == 1 ? 0 : 1;
        if (hf__mf_set_threads(mf, th)) return 1;
        hf__mf_set_memory(mf, HF__MF_MEMORY); /* forces a full prepare */
        hf__mf_reset(mf);
        const double t0 = wall();
        if (hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d)) return 1;
        const double t1 = wall();
        if (hf__mf_apply(mf, f, u[slot])) {
          fprintf(stderr, "%s\n", hf__mf_message(mf));
          return 1;
        }
        const double t2 = wall();
        tp[slot][r] = t1 - t0;
        ta[slot][r] = t2 - t1;
        tt[slot][r] = t2 - t0;
        iters[slot] = hf__mf_iterations(mf);
        if (c == 1) same = same && memcmp(u[0], u[1], 3 * n * sizeof *u[0]) == 0;
      }
    double best[2];
    for (int slot = 0; slot < 2; ++slot) {
      qsort(tp[slot], (size_t)reps, sizeof(double), cmp);
      qsort(ta[slot], (size_t)reps, sizeof(double), cmp);
      qsort(tt[slot], (size_t)reps, sizeof(double), cmp);
      best[slot] = tt[slot][0];
    }
    for (int slot = 0; slot < 2; ++slot) {
      const int m = reps / 2, w = reps - 1;
      printf("%6zu %7d %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %5d", n, slot ? T : 1, tp[slot][0],
             tp[slot][m], tp[slot][w], ta[slot][0], ta[slot][m], ta[slot][w], tt[slot][0], tt[slot][m], tt[slot][w],
             iters[slot]);
      if (slot) printf(" %9.2f %9s\n", best[0] / best[1], same ? "yes" : "NO");
      else printf(" %9s %9s\n", "", "");
    }
    fflush(stdout);
    lub_free(&l);
    free(x);
    free(f);
    free(u[0]);
    free(u[1]);
  }
  hf__mf_destroy(mf);
  hf__mp_destroy(mp);
  return 0;
}
