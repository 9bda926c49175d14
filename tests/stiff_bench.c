/* Benchmark (not a test): the cost of a ros34pw2 step beyond its mobility
 * applies against the bead count, dense W against fiber-block W
 * (hf_stepper_set_jacobian_mode), with the peak memory of each case.
 *
 *   stiff_bench STEPS M1 [M2 ...]
 *
 * Clouds of M/4 four-bead fibers of the paper's material on a cubic lattice
 * (5 d spacing, orientations from a fixed pseudo-random sequence) fall under
 * Rotne-Prager, whose apply is cheap (O(M^2), no solve). Each case runs in a
 * child process (its peak RSS is its own): STEPS accepted steps, the CPU time
 * of the mobility evaluator's applies timed inside a wrapping evaluator, the
 * rest (forces, W, factorisations, solves, pair searches) reported per step
 * and per step and bead. Dense W is skipped above 1024 beads. Public API only. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "hydrofiber.h"
#include "hydrofiber/evaluator.h"

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* rp behind a timer: applies and matrices timed separately */
typedef struct timed {
  hf_mobility *inner;
  double t_apply, t_matrix;
  size_t napply;
} timed;

static int timed_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  (void)m;
  timed *T = impl;
  const double t0 = cpu_now();
  const int rc = hf_mobility_apply(T->inner, n, x, f, u);
  T->t_apply += cpu_now() - t0;
  T->napply++;
  return rc;
}

static int timed_matrix(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  (void)m;
  timed *T = impl;
  const double t0 = cpu_now();
  const int rc = hf_mobility_matrix(T->inner, n, x, mat);
  T->t_matrix += cpu_now() - t0;
  return rc;
}

static double lcg(unsigned long long *s) {
  *s = *s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)(*s >> 11) / 9007199254740992.0;
}

/* One case in this process: prints a line; 0 on success. */
static int run_case(size_t M, int mode, int steps) {
  const double pi = 3.14159265358979323846, g[3] = {0, 0, -0.25};
  hf_system *sys;
  hf_system_create(&sys);
  const size_t nf = M / 4, side = (size_t)ceil(cbrt((double)nf));
  unsigned long long seed = 12345;
  for (size_t f = 0; f < nf; f++) {
    const double c[3] = {5.0 * (double)(f % side), 5.0 * (double)(f / side % side), 5.0 * (double)(f / side / side)};
    const double th = acos(2.0 * lcg(&seed) - 1.0), ph = 2.0 * pi * lcg(&seed);
    if (hf_system_add_straight_fiber(sys, c, th, ph, 4, 1.01) != HF_OK) return 1;
  }
  hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  hf_system_add_constant_force(sys, g);
  timed T = {NULL, 0.0, 0.0, 0};
  if (hf_mobility_create(&T.inner, "rp", 0.5, 1 / pi) != HF_OK) return 1;
  const hf_mobility_ops ops = {HF_MOBILITY_OPS_VERSION, sizeof ops, "timed-rp", HF_MOBILITY_TRANSLATION_INVARIANT,
                               timed_apply, timed_matrix, NULL, NULL, NULL};
  hf_mobility *mob;
  hf_stepper *st;
  if (hf_mobility_create_custom(&mob, &ops, &T, 0.5, 1 / pi) != HF_OK) return 1;
  if (hf_stepper_create(&st, "ros34pw2", sys, mob) != HF_OK) return 1;
  if (hf_stepper_set_jacobian_mode(st, mode) != HF_OK) return 1;
  hf_stepper_set_tolerances(st, 1e-6, 1e-8);
  double t = 0.0;
  const double t0 = cpu_now();
  for (int i = 0; i < steps; i++)
    if (hf_stepper_step(st, &t, 1e9) != HF_OK) {
      const char *msg;
      hf_stepper_last_error(st, &msg);
      fprintf(stderr, "M = %zu: %s\n", M, msg);
      return 1;
    }
  const double total = cpu_now() - t0;
  const double rest = total - T.t_apply, per = rest / steps;
  printf("| %zu | %s | %d | %.4g | %.4g | %.4g | %.4g | %.3g |", M, mode == HF_JACOBIAN_DENSE ? "dense" : "fiber blocks",
         steps, total / steps, T.t_apply / steps, (double)T.napply / steps, per, 1e6 * per / (double)M);
  fflush(stdout);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_mobility_destroy(&T.inner);
  hf_system_destroy(&sys);
  return 0;
}

int main(int argc, char **argv) {
  if (argc < 3) {
    fprintf(stderr, "usage: stiff_bench STEPS M1 [M2 ...]\n");
    return 2;
  }
  const int steps = atoi(argv[1]);
  printf("ros34pw2 under Rotne-Prager, clouds of four-bead fibers, %d steps a case, one process a case\n\n", steps);
  printf("| M | W | steps | CPU s/step | applies s/step | applies/step | rest s/step | rest us/(step bead) | "
         "peak RSS MB |\n|---|---|---|---|---|---|---|---|---|\n");
  for (int a = 2; a < argc; a++) {
    const size_t M = (size_t)strtoul(argv[a], NULL, 10);
    for (int mode = HF_JACOBIAN_DENSE; mode <= HF_JACOBIAN_FIBER_BLOCKS; mode++) {
      if (mode == HF_JACOBIAN_DENSE && M > 1024) continue;
      fflush(stdout);
      const pid_t pid = fork();
      if (pid < 0) return 1;
      if (pid == 0) _exit(run_case(M, mode, steps));
      int status;
      struct rusage ru;
      if (wait4(pid, &status, 0, &ru) < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        printf(" failed |\n");
        continue;
      }
      printf(" %.1f |\n", (double)ru.ru_maxrss / 1024.0);
    }
  }
  return 0;
}
