/* Benchmark (not a test): the matrix-free engine on 1 thread against T threads,
 * wall clock, on clouds of four-bead fibers (mean spacing 3 d, as
 * matfree_bench), L = 3 with the lubrication corrections of the default
 * tolerance's cut-off. Each repetition prepares the configuration from scratch
 * (pair data, clusters, factors) and applies cold (no warm start); the thread
 * counts alternate within a repetition so that both see the same machine load.
 * Prints per thread count the best, median and worst of prepare, apply and
 * their sum, the ratio of the best sums, and checks that the velocities are
 * bit for bit equal, and for the best repetition the CPU time of the process
 * and of the main thread (OpenMP's master: it runs the serial parts and its
 * share of each parallel loop, so on dedicated cores with a passive wait
 * policy its CPU time is the wall time; the ratio of the main thread's CPU
 * times estimates the speed-up where a loaded machine's wall clock cannot).
 * Usage: matfree_threads_bench T reps mem_MB M1 [M2 ...] (mem_MB: cap of the
 * stored pair data, 0: the default 768 MB, -1: none stored, all recomputed) */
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

static double cpu(clockid_t which) {
  struct timespec t;
  clock_gettime(which, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void *a, const void *b) {
  const double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

enum { MAXREP = 32 };

int main(int argc, char **argv) {
  if (argc < 5) {
    fprintf(stderr, "usage: matfree_threads_bench T reps mem_MB M1 [M2 ...]\n");
    return 2;
  }
  const int T = atoi(argv[1]), reps = atoi(argv[2]), mem = atoi(argv[3]);
  const size_t cap = mem == 0 ? HF__MF_MEMORY : mem < 0 ? 0 : (size_t)mem << 20;
  if (T < 2 || reps < 1 || reps > MAXREP) return 2;
  hf__mp *mp = NULL;
  hf__mf *mf = NULL;
  if (hf__mp_create(&mp, 3) || hf__mf_create(&mf, 3)) return 1;
  printf("L = 3, lubrication cut-off 8.05 radii, pair data cap %zu MB, %d repetitions, wall seconds: best / "
         "median / worst; cpu, main: CPU seconds of the process and of the main thread, best repetition\n", cap >> 20, reps);
  printf("%6s %7s %26s %26s %26s %7s %7s %5s %9s %9s %9s\n", "M", "threads", "prepare", "apply", "prepare+apply",
         "cpu", "main", "iter", "speedup", "main_sp", "same_bits");
  for (int k = 4; k < argc; ++k) {
    const size_t n = (size_t)atol(argv[k]) / 4 * 4;
    double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u[2];
    u[0] = malloc(3 * n * sizeof *u[0]);
    u[1] = malloc(3 * n * sizeof *u[1]);
    if (!x || !f || !u[0] || !u[1] || fiber_cloud(n / 4, 0.2, 1000 + n, x)) return 1;
    uint64_t s = 17;
    for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * fc_rand(&s) - 1.0 - (i % 3 == 2);
    lub l = {0};
    if (lub_pairs(mp, n, x, 8.05, &l)) return 1;
    double tp[2][MAXREP], ta[2][MAXREP], tt[2][MAXREP], cbest[2] = {0, 0}, mbest[2] = {0, 0};
    int iters[2] = {0, 0}, same = 1;
    for (int r = 0; r < reps; ++r)
      for (int c = 0; c < 2; ++c) {
        const int th = (r % 2 == 0) == (c == 0) ? 1 : T; /* alternate which count goes first */
        const int slot = th == 1 ? 0 : 1;
        if (hf__mf_set_threads(mf, th)) return 1;
        hf__mf_set_memory(mf, cap); /* forces a full prepare */
        hf__mf_reset(mf);
        const double c0 = cpu(CLOCK_PROCESS_CPUTIME_ID), m0 = cpu(CLOCK_THREAD_CPUTIME_ID), t0 = wall();
        if (hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d)) return 1;
        const double t1 = wall();
        if (hf__mf_apply(mf, f, u[slot])) {
          fprintf(stderr, "%s\n", hf__mf_message(mf));
          return 1;
        }
        const double t2 = wall(), c2 = cpu(CLOCK_PROCESS_CPUTIME_ID), m2 = cpu(CLOCK_THREAD_CPUTIME_ID);
        tp[slot][r] = t1 - t0;
        ta[slot][r] = t2 - t1;
        int best = 1;
        for (int q = 0; q < r; ++q) best = best && t2 - t0 < tt[slot][q];
        if (best) {
          cbest[slot] = c2 - c0;
          mbest[slot] = m2 - m0;
        }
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
      printf("%6zu %7d %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %7.3f %7.3f %5d", n, slot ? T : 1, tp[slot][0],
             tp[slot][m], tp[slot][w], ta[slot][0], ta[slot][m], ta[slot][w], tt[slot][0], tt[slot][m], tt[slot][w],
             cbest[slot], mbest[slot], iters[slot]);
      if (slot) printf(" %9.2f %9.2f %9s\n", best[0] / best[1], mbest[0] / mbest[1], same ? "yes" : "NO");
      else printf(" %9s %9s %9s\n", "", "", "");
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
