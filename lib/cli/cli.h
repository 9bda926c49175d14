/* Shared pieces of the hydrofiber command-line tool. */
#ifndef HF_CLI_H
#define HF_CLI_H

#include <stddef.h>
#include <stdio.h>

int cmd_mobility(int argc, char **argv);
int cmd_run(int argc, char **argv);
int cmd_demo(int argc, char **argv);
int cmd_bench(int argc, char **argv);
/* `bench long`: arguments after "bench long" (lib/cli/cmd_bench_long.c). */
int cmd_bench_long(int argc, char **argv);
/* One run of a scene text with key/value overrides kv to t_end or the end-bead
 * distance dend (0: none), steps landing on multiples of dt_out (0: none). */
typedef struct bench_long_result {
  int status, stop;
  double t, wall, cpu;
  size_t steps, rejected, mobility, matrices;
} bench_long_result;
/* Largest distance between corresponding beads of two position arrays (3 nb). */
double bench_max_bead_distance(const double *a, const double *b, size_t nb);
int bench_long_run(const char *scene_text, const char *const *kv, double t_end, double dend, double dt_out,
                   bench_long_result *out);
int cmd_paper(int argc, char **argv);

/* mkdir -p: 0, or -1 with errno. */
int cli_mkdirs(const char *dir);

/* The output folder of a command: created if missing and writable, checked
 * before any work is done; otherwise a message "CMD: cannot write into DIR: ..."
 * on stderr and -1. */
int cli_output_dir(const char *cmd, const char *dir);

/* Parse a finite double; prints an error naming the option and returns 0 on failure. */
int cli_real(const char *opt, const char *text, double *out);

/* Read "x y z" lines ('#' comments, blank lines ignored) from f into a
 * malloc'ed array *x of *n beads. Returns 0, or -1 with a message in err
 * ("LINE: ..."). */
int cli_read_positions(FILE *f, double **x, size_t *n, char *err, size_t errlen);

/* Same, from a memory buffer (for the fuzzer and tests). */
int cli_parse_positions(const char *text, size_t len, double **x, size_t *n, char *err,
                        size_t errlen);

/* Progress line with ETA on stderr, only when stderr is a terminal (demo). */
typedef struct cli_progress {
  int enabled;
  double wall0, last;
  const char *label;
} cli_progress;
void cli_progress_init(cli_progress *p, const char *label);
int cli_progress_cb(double t, double t_end, void *ud);
void cli_progress_done(cli_progress *p);

#endif
