/* hf-bench: benchmarks of libhydrofiber (mobility.c, steppers.c, long.c). */
#ifndef HF_BENCH_H
#define HF_BENCH_H

#include <stddef.h>

/* The subcommands; argv[0] is the subcommand's name. */
int bench_mobility(int argc, char **argv);
int bench_steppers(int argc, char **argv);
int bench_long(int argc, char **argv);

/* The work counters of a stepper (hf_stepper_num_*). */
typedef struct hf_stepper hf_stepper;
typedef struct bench_counts {
  size_t steps, rejected, forces, mobility, matrices, reuses, jacobians, solves;
} bench_counts;
void bench_counts_read(const hf_stepper *st, bench_counts *c);

/* One run of a scene text with "key", "value" overrides kv (NULL-terminated)
 * to t_end or the end-bead distance dend (0: none), with output interval
 * dt_out (0: none), as `hydrofiber run` does it. */
typedef struct bench_long_result {
  int status, stop;
  double t, wall, cpu;
  size_t steps, rejected, mobility, matrices;
} bench_long_result;
int bench_long_run(const char *scene_text, const char *const *kv, double t_end, double dend, double dt_out,
                   bench_long_result *out);

/* Largest distance between corresponding beads of two position arrays (3 nb). */
double bench_max_bead_distance(const double *a, const double *b, size_t nb);

#endif
