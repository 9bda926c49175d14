/* Shared pieces of the hydrofiber command-line tool. */
#ifndef HF_CLI_H
#define HF_CLI_H

#include <stddef.h>
#include <stdio.h>

int cmd_mobility(int argc, char **argv);
int cmd_run(int argc, char **argv);
int cmd_demo(int argc, char **argv);

/* Runs `gnuplot SCRIPT` with DIR as its working folder, without a shell
 * (lib/cli/gnuplot.c): 0, 1 when gnuplot is not installed, -1 when it failed. */
int cli_gnuplot(const char *dir, const char *script);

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
/* Monotonic wall-clock seconds (progress lines, ETAs). */
double cli_wall_now(void);
void cli_progress_init(cli_progress *p, const char *label);
int cli_progress_cb(double t, double t_end, void *ud);
void cli_progress_done(cli_progress *p);

#endif
