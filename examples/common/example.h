/* Helpers shared by the example programs under examples/ (hf-paper, hf-bench):
 * the paper's scenes, output folders, observables.csv read by column name,
 * runs of a scene into a folder (with a wall-time budget), run.txt keys, and
 * gnuplot started without a shell. Public API of libhydrofiber only. */
#ifndef HF_EXAMPLE_H
#define HF_EXAMPLE_H

#include <stddef.h>
#include <stdio.h>

/* ---- the paper's scenes S1-S4 (examples/scenes/S?.scene, embedded at build time) ---- */
#define EX_NSCENES 4
extern const char *const ex_scene_names[EX_NSCENES]; /* "S1".."S4" */
const char *ex_scene_text(int s);                    /* s = 0..3 */

/* ---- clocks ---- */
double ex_wall(void); /* monotonic seconds */
double ex_cpu(void);  /* CPU seconds of this process */

/* ---- arguments and folders ---- */
/* A finite double from text; prints "PROG: OPT needs a finite number" and returns 0 on failure. */
int ex_real(const char *prog, const char *opt, const char *text, double *out);
/* mkdir -p: 0, or -1 with errno. */
int ex_mkdirs(const char *dir);
/* The output folder: made if missing and checked writable before any work;
 * otherwise "PROG: cannot write into DIR: ..." on stderr and -1. */
int ex_output_dir(const char *prog, const char *dir);

/* ---- a CSV (observables.csv) read by column names ---- */
#define EX_CSV_MAXCOL 64
typedef struct ex_csv {
  int ncol;
  char name[EX_CSV_MAXCOL][24];
  size_t nrow, cap;
  double *v; /* nrow x EX_CSV_MAXCOL */
} ex_csv;
/* 0, or -1 (missing file, no header, out of memory); c is then empty. */
int ex_csv_read(ex_csv *c, const char *path);
void ex_csv_free(ex_csv *c);
int ex_csv_col(const ex_csv *c, const char *name); /* -1 if absent */
/* Row r of the named column; NAN if the column is absent. */
double ex_csv_at(const ex_csv *c, size_t r, const char *name);
/* Last row of the named column; NAN if empty or absent. */
double ex_csv_last(const ex_csv *c, const char *name);
/* Column interpolated linearly at time t (column "t"); the last row past the end. */
double ex_csv_interp(const ex_csv *c, const char *name, double t);
/* First time the mean centre height (zc1 + zc2)/2 reaches -depth; NAN if never. */
double ex_fall_time(const ex_csv *c, double depth);
/* Maximum of the column (of its absolute value if absval) over t <= tmax, and its time. */
double ex_col_max(const ex_csv *c, const char *name, int absval, double tmax, double *t_at);
/* The output times around the maximum m at t_at (t <= tmax) over which the
 * column stays within frac of m: how sharp the maximum is. */
void ex_peak_span(const ex_csv *c, const char *name, int absval, double tmax, double m, double t_at, double frac,
                  double *t_lo, double *t_hi);

/* ---- runs of a scene into a folder ---- */
typedef struct ex_run {
  int status; /* HF_OK; -1 a failure; -2 the wall-time budget ran out */
  double t_final, wall;
  int stop;
} ex_run;
/* Scene `text` (named `name` in messages) with "key", "value" overrides kv
 * (NULL-terminated, may be NULL) run by hf_scene_run into dir; errors on stderr
 * prefixed by prog. The wall time is also written to dir/wall.txt, so that a
 * page can later be rewritten from the folder alone. */
ex_run ex_run_scene(const char *prog, const char *text, const char *name, const char *const *kv, const char *dir);
/* As ex_run_scene, in a child process stopped after budget seconds of wall
 * time (status -2): a run that grinds must not hold the rest hostage. */
ex_run ex_run_scene_budget(const char *prog, const char *text, const char *name, const char *const *kv,
                           const char *dir, unsigned budget);
/* 1 when dir holds a finished run (run.txt with status 0, and wall.txt). */
int ex_run_done(const char *dir);
/* The wall time dir/wall.txt records; NAN if absent. */
double ex_run_wall(const char *dir);
/* The value of `key` in dir/run.txt ("key = value" lines) into buf; "" if absent. */
void ex_run_key(const char *dir, const char *key, char *buf, size_t len);

/* ---- gnuplot, started without a shell ---- */
/* Writes `script` to dir/script_name and runs `gnuplot script_name` with dir as
 * its working folder (fork and exec: no shell sees dir). Returns 0, 1 when
 * gnuplot is not installed (a message says what to run), -1 on failure. */
int ex_gnuplot(const char *prog, const char *dir, const char *script_name, const char *script);

#endif
