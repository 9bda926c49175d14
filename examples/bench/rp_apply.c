/* Speed of the Rotne-Prager apply on the public API: M^2 / (time of one apply)
 * for random clouds of M beads (mean spacing 3 d), best of a few repetitions,
 * one core. A benchmark, not a test.
 * Usage: hydrofiber-rp-bench [M ...]   (default 256 1024 4096) */
#include <hydrofiber.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

static double now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

int main(int argc, char **argv) {
  size_t sizes[16] = {256, 1024, 4096};
  int ns = 3;
  if (argc > 1) {
    ns = 0;
    for (int k = 1; k < argc && ns < 16; ++k) sizes[ns++] = (size_t)strtoul(argv[k], NULL, 10);
  }
  hf_mobility *m = NULL;
  if (hf_mobility_create(&m, "rp", 1.0, 1.0) != HF_OK) return 1;
  printf("%8s %12s %14s\n", "M", "apply_s", "M^2/s");
  for (int k = 0; k < ns; ++k) {
    const size_t n = sizes[k];
    double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u);
    if (!x || !f || !u) return 1;
    unsigned long long s = 88172645463325252ULL;
    double side = 1.0;
    while (side * side * side < 216.0 * (double)n) side += 0.5; /* 6 radii per bead */
    for (size_t i = 0; i < 3 * n; ++i) {
      s ^= s << 13, s ^= s >> 7, s ^= s << 17;
      x[i] = side * (double)(s >> 11) / 9007199254740992.0;
      f[i] = (double)(s & 1023) / 1024.0 - 0.5;
    }
    const int reps = n <= 1024 ? 20 : 3;
    double best = 1e30;
    for (int r = 0; r < reps; ++r) {
      const double t0 = now();
      if (hf_mobility_apply(m, n, x, f, u) != HF_OK) return 1;
      const double t = now() - t0;
      if (t < best) best = t;
    }
    printf("%8zu %12.6f %14.4g\n", n, best, (double)n * (double)n / best);
    free(x);
    free(f);
    free(u);
  }
  hf_mobility_destroy(&m);
  return 0;
}
