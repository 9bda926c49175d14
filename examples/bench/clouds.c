/* Benchmark of the multipole evaluator on clouds of fibers (issue 12 §4), on
 * the public API. Not a test: it prints a table and, with --out DIR, writes
 * DIR/clouds.dat, DIR/clouds-bench.md (the page docs/clouds-bench.md) and
 * DIR/clouds-cost.png (cost against M, by gnuplot without a shell).
 *
 *   hydrofiber-clouds-bench [--out DIR] [--big] [--sizes 64,128,256] [--large 1024]
 *
 * Clouds: four-bead fibers of the paper's material (examples/cloud/cloud_gen.h),
 * centres in a ball sized for a mean bead spacing of 3 d, surface gaps >= 0.2 d,
 * seed 1; forces: gravity plus a seeded random part of the same size (so that
 * the velocities are not all alike). Multipole L = 3 with lubrication,
 * torque-free velocities (hf_mobility_apply), one thread: run it with
 * OPENBLAS_NUM_THREADS=1. Every apply is on a fresh evaluator (the iterative
 * path's per-configuration set-up included), then once more with the forces
 * changed by 0.1 % ("warm": the warm-started Krylov solve). Times are CPU
 * seconds of this process (robust to other jobs on a shared machine); peak
 * memory is the process's peak resident size, measured in order of growing
 * need: the Rotne-Prager rate and the large iterative applies first, the dense
 * ones last. --big adds M = 4096 (about a minute).
 *
 * The reference of issue 12 §4 is measured in the same run: one dense
 * Cholesky (LAPACKE_dpotrf, OpenBLAS) of order 5 760, the dense Galerkin
 * system at M = 128 (a diagonally dominant SPD matrix of that order: the
 * factorisation's cost does not depend on the values), against one whole
 * `hydrofiber mobility --model multipole --solver iterative --apply FORCES`
 * process at M = 1 024 (wall time from spawn to exit, and its peak memory),
 * the CLI found next to this program or given by --cli PATH; and one cold
 * apply at M = 1 024 on two threads against one (wall, best of 3). */
#define _POSIX_C_SOURCE 200809L
#include "../cloud/cloud_gen.h"
#include "example.h"

#include <errno.h>
#include <fcntl.h>
#include <lapacke.h>
#include <spawn.h>
#include <stdio.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

extern char **environ;

static double cpu_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double wall_now(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static double peak_mb(void) {
  struct rusage ru;
  getrusage(RUSAGE_SELF, &ru);
  return (double)ru.ru_maxrss / 1024.0; /* Linux: kilobytes */
}

typedef struct row {
  size_t m;
  double t_dense, t_iter, t_warm, err, peak_mb;
  int iters, warm_iters;
} row;

typedef struct problem {
  size_t n;
  double *x, *f, *f2;
} problem;

static void problem_free(problem *p) {
  free(p->x);
  free(p->f);
  free(p->f2);
}

static int problem_make(size_t m, problem *p) {
  cloud c;
  const size_t nf = m / CLOUD_BEADS;
  p->n = CLOUD_BEADS * nf;
  p->x = p->f = p->f2 = NULL;
  if (cloud_make(&c, nf, cloud_radius_for_spacing(nf, 3.0), 0.2, 1)) return -1;
  p->x = c.x;
  c.x = NULL;
  cloud_free(&c);
  p->f = malloc(3 * p->n * sizeof *p->f);
  p->f2 = malloc(3 * p->n * sizeof *p->f2);
  if (!p->f || !p->f2) return -1;
  uint64_t s = 12345;
  for (size_t i = 0; i < 3 * p->n; ++i) {
    p->f[i] = CLOUD_BEAD_WEIGHT * (2.0 * cloud_rand(&s) - 1.0) - (i % 3 == 2 ? CLOUD_BEAD_WEIGHT : 0.0);
    p->f2[i] = p->f[i] * (1.0 + 1e-3 * (2.0 * cloud_rand(&s) - 1.0));
  }
  return 0;
}

static int make_mobility(const char *model, const char *solver, hf_mobility **m);

/* Wall seconds of one cold apply (fresh evaluator) on `threads` threads. */
static double threads_apply(const problem *p, int threads, double *u) {
  hf_mobility *m = NULL;
  if (make_mobility("multipole", "iterative", &m) || hf_mobility_set_threads(m, threads)) {
    hf_mobility_destroy(&m);
    return -1.0;
  }
  const double t0 = wall_now();
  const int rc = hf_mobility_apply(m, p->n, p->x, p->f, u);
  const double t = wall_now() - t0;
  hf_mobility_destroy(&m);
  return rc ? -1.0 : t;
}

static int make_mobility(const char *model, const char *solver, hf_mobility **m) {
  int rc = hf_mobility_create(m, model, CLOUD_RADIUS, CLOUD_VISCOSITY);
  if (!rc && !strcmp(model, "multipole")) {
    rc = hf_mobility_set_order(*m, 3);
    if (!rc) rc = hf_mobility_set_lubrication(*m, 1);
    if (!rc) rc = hf_mobility_set_solver(*m, solver);
  }
  if (rc) {
    fprintf(stderr, "clouds-bench: mobility %s/%s: %s\n", model, solver, hf_strerror(rc));
    hf_mobility_destroy(m);
  }
  return rc;
}

/* One cold apply on a fresh evaluator, then a warm one; times in CPU s. */
static int timed_apply(const problem *p, const char *solver, double *u, double *t_cold, double *t_warm, int *it,
                       int *it_warm) {
  hf_mobility *m = NULL;
  double *u2 = malloc(3 * p->n * sizeof *u2);
  int rc = u2 ? make_mobility("multipole", solver, &m) : HF_ENOMEM;
  double t0 = cpu_now();
  if (!rc) rc = hf_mobility_apply(m, p->n, p->x, p->f, u);
  *t_cold = cpu_now() - t0;
  *it = m ? hf_mobility_solver_iterations(m) : 0;
  t0 = cpu_now();
  if (!rc) rc = hf_mobility_apply(m, p->n, p->x, p->f2, u2);
  *t_warm = cpu_now() - t0;
  *it_warm = m ? hf_mobility_solver_iterations(m) : 0;
  if (rc) {
    const char *msg = hf_strerror(rc);
    if (m) hf_mobility_last_error(m, &msg);
    fprintf(stderr, "clouds-bench: %s apply at M = %zu: %s\n", solver, p->n, msg);
  }
  hf_mobility_destroy(&m);
  free(u2);
  return rc;
}

static double rp_rate(size_t m) {
  problem p;
  hf_mobility *rp = NULL;
  double best = 1e30;
  double *u = NULL;
  if (problem_make(m, &p) || make_mobility("rp", "", &rp) || !(u = malloc(3 * p.n * sizeof *u))) best = -1;
  for (int r = 0; r < 10 && best > 0; ++r) {
    const double t0 = cpu_now();
    if (hf_mobility_apply(rp, p.n, p.x, p.f, u)) best = -1;
    else best = fmin(best, cpu_now() - t0);
  }
  hf_mobility_destroy(&rp);
  free(u);
  problem_free(&p);
  return best > 0 ? (double)p.n * (double)p.n / best : -1;
}

/* One Cholesky factorisation of order n on this thread: wall and CPU
 * seconds, best of reps (the matrix rebuilt before each). */
static int cholesky_time(lapack_int n, int reps, double *wall, double *cpu) {
  double *A = malloc((size_t)n * (size_t)n * sizeof *A);
  if (!A) return -1;
  *wall = *cpu = INFINITY;
  for (int r = 0; r < reps; ++r) {
    uint64_t s = 777;
    for (lapack_int j = 0; j < n; ++j)
      for (lapack_int i = j; i < n; ++i)
        A[(size_t)j * (size_t)n + (size_t)i] = i == j ? (double)n : (2.0 * cloud_rand(&s) - 1.0) / (double)n;
    const double w0 = wall_now(), c0 = cpu_now();
    const lapack_int info = LAPACKE_dpotrf(LAPACK_COL_MAJOR, 'L', n, A, n);
    const double w = wall_now() - w0, c = cpu_now() - c0;
    if (info) {
      free(A);
      return -1;
    }
    *wall = fmin(*wall, w);
    *cpu = fmin(*cpu, c);
  }
  free(A);
  return 0;
}

/* A new file only ("wx", C11): a file of that name already there is the
 * user's, never overwritten. */
static int write_vectors(const char *path, size_t n, const double *v) {
  FILE *fp = fopen(path, "wx");
  if (!fp) {
    fprintf(stderr, "clouds-bench: cannot create %s (%s)\n", path, strerror(errno));
    return -1;
  }
  for (size_t i = 0; i < n; ++i) fprintf(fp, "%.17g %.17g %.17g\n", v[3 * i], v[3 * i + 1], v[3 * i + 2]);
  return fclose(fp) ? -1 : 0;
}

typedef struct cli_run {
  double wall, user, sys, peak_mb;
} cli_run;

/* One `cli mobility --model multipole --solver iterative --apply F X` process
 * (output to /dev/null): wall time from spawn to exit, its CPU times and
 * peak resident memory (RUSAGE_CHILDREN). The positions and forces go to files in dir. */
static int cli_apply(const char *cli, const char *dir, const problem *p, cli_run *out) {
  char xs[4096], fs[4096];
  snprintf(xs, sizeof xs, "%s/clouds-bench-x.txt", dir);
  snprintf(fs, sizeof fs, "%s/clouds-bench-f.txt", dir);
  if (write_vectors(xs, p->n, p->x)) return -1;
  if (write_vectors(fs, p->n, p->f)) {
    remove(xs);
    return -1;
  }
  char *args[] = {(char *)cli, "mobility", "--model", "multipole", "--solver", "iterative", "--apply", fs, xs, NULL};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid;
  const double w0 = wall_now();
  int status = 0;
  struct rusage r0, ru; /* RUSAGE_CHILDREN: the waited-for children so far; this one is the difference */
  int rc = getrusage(RUSAGE_CHILDREN, &r0) ? errno : posix_spawn(&pid, cli, &fa, NULL, args, environ);
  posix_spawn_file_actions_destroy(&fa);
  if (!rc && (waitpid(pid, &status, 0) != pid || getrusage(RUSAGE_CHILDREN, &ru))) rc = errno;
  remove(xs); /* ours: created above */
  remove(fs);
  if (rc) {
    fprintf(stderr, "clouds-bench: cannot run %s: %s\n", cli, strerror(rc));
    return -1;
  }
  out->wall = wall_now() - w0;
  out->user = (double)(ru.ru_utime.tv_sec - r0.ru_utime.tv_sec) + 1e-6 * (double)(ru.ru_utime.tv_usec - r0.ru_utime.tv_usec);
  out->sys = (double)(ru.ru_stime.tv_sec - r0.ru_stime.tv_sec) + 1e-6 * (double)(ru.ru_stime.tv_usec - r0.ru_stime.tv_usec);
  out->peak_mb = (double)ru.ru_maxrss / 1024.0; /* the largest child's: these runs are alike */
  if (!WIFEXITED(status) || WEXITSTATUS(status)) {
    fprintf(stderr, "clouds-bench: %s mobility --apply failed\n", cli);
    return -1;
  }
  return 0;
}

static int parse_sizes(const char *s, size_t *out, int max) {
  int n = 0;
  while (*s && n < max) {
    char *end;
    const unsigned long v = strtoul(s, &end, 10);
    if (end == s || v < CLOUD_BEADS || (*end && *end != ',')) return -1;
    out[n++] = v;
    s = *end ? end + 1 : end;
  }
  return n;
}

static void write_table(FILE *fp, const row *rows, const double *expo, int nrows) {
  fprintf(fp, "| M | dense s | iterative s | iterations | warm s (it.) | dense / iterative | rel. error | "
              "cost exponent from previous M | peak MB |\n|---|---|---|---|---|---|---|---|---|\n");
  for (int i = 0; i < nrows; ++i) {
    const row *r = &rows[i];
    char dense[32] = "—", ratio[32] = "—", err[32] = "—", ex[32] = "—";
    if (isfinite(r->t_dense)) snprintf(dense, sizeof dense, "%.3f", r->t_dense);
    if (isfinite(r->t_dense)) snprintf(ratio, sizeof ratio, "%.1f", r->t_dense / r->t_iter);
    if (isfinite(r->err)) snprintf(err, sizeof err, "%.1e", r->err);
    if (isfinite(expo[i])) snprintf(ex, sizeof ex, "%.2f", expo[i]);
    fprintf(fp, "| %zu | %s | %.3f | %d | %.3f (%d) | %s | %s | %s | %.0f |\n", r->m, dense, r->t_iter, r->iters,
            r->t_warm, r->warm_iters, ratio, err, ex, r->peak_mb);
  }
}

int main(int argc, char **argv) {
  const char *out = NULL, *cli = NULL;
  char cli_buf[4096];
  size_t small[8] = {64, 128, 256}, large[4] = {1024};
  int nsmall = 3, nlarge = 1;
  for (int i = 1; i < argc; ++i) {
    if (!strcmp(argv[i], "--big")) {
      large[nlarge < 4 ? nlarge++ : 3] = 4096;
    } else if (!strcmp(argv[i], "--out") && i + 1 < argc) {
      out = argv[++i];
    } else if (!strcmp(argv[i], "--sizes") && i + 1 < argc) {
      if ((nsmall = parse_sizes(argv[++i], small, 8)) < 1) return fprintf(stderr, "clouds-bench: bad --sizes\n"), 2;
    } else if (!strcmp(argv[i], "--large") && i + 1 < argc) {
      if ((nlarge = parse_sizes(argv[++i], large, 4)) < 0) return fprintf(stderr, "clouds-bench: bad --large\n"), 2;
    } else if (!strcmp(argv[i], "--cli") && i + 1 < argc) {
      cli = argv[++i];
    } else {
      fprintf(stderr, "usage: hydrofiber-clouds-bench [--out DIR] [--big] [--sizes M,..] [--large M,..] [--cli PATH]\n");
      return 2;
    }
  }
  if (!cli) { /* the CLI next to this program */
    const char *slash = strrchr(argv[0], '/');
    snprintf(cli_buf, sizeof cli_buf, "%.*shydrofiber", slash ? (int)(slash - argv[0] + 1) : 0, argv[0]);
    cli = cli_buf;
  }
  const char *blas = getenv("OPENBLAS_NUM_THREADS");
  if (!blas || strcmp(blas, "1"))
    fprintf(stderr, "clouds-bench: set OPENBLAS_NUM_THREADS=1 for one-core numbers\n");
  if (out && mkdir(out, 0755) && errno != EEXIST) {
    fprintf(stderr, "clouds-bench: %s: %s\n", out, strerror(errno));
    return 1;
  }

  /* The reference first, while this process is small (a spawned child's peak
   * memory counts its parent's pages until it execs): the whole CLI call at
   * M = 1 024, three times, each a new process, then one dense Cholesky of
   * order 5 760, best of 2. */
  const lapack_int chol_n = 5760;
  const size_t cli_m = 1024;
  double chol_wall, chol_cpu;
  cli_run cr = {INFINITY, 0, 0, 0}, runs[3];
  {
    problem cp;
    if (problem_make(cli_m, &cp)) return 1;
    for (int r = 0; r < 3; ++r) {
      if (cli_apply(cli, out ? out : ".", &cp, &runs[r])) return 1;
      if (runs[r].wall < cr.wall) cr = runs[r];
    }
    problem_free(&cp);
  }
  if (cholesky_time(chol_n, 2, &chol_wall, &chol_cpu)) return fprintf(stderr, "clouds-bench: Cholesky failed\n"), 1;
  printf("`hydrofiber mobility --solver iterative --apply` at M = %zu, three processes: %.3f, %.3f, %.3f s wall; best "
         "%.3f s (%.3f user + %.3f sys), peak %.0f MB\n", cli_m, runs[0].wall, runs[1].wall, runs[2].wall, cr.wall,
         cr.user, cr.sys, cr.peak_mb);
  printf("dense Cholesky of order %d (LAPACKE_dpotrf, best of 2): %.3f s wall, %.3f s CPU; CLI / Cholesky %.2f\n",
         (int)chol_n, chol_wall, chol_cpu, cr.wall / chol_wall);
  fflush(stdout);

  const size_t rp_m = 1024;
  const double rate = rp_rate(rp_m);
  printf("Rotne-Prager apply at M = %zu: M^2/(CPU time of one apply) = %.3g per second\n", rp_m, rate);

  row rows[12];
  int nrows = 0;
  for (int k = 0; k < nlarge; ++k) { /* iterative only: the dense path would need ~16 GB at 1024 */
    problem p;
    row *r = &rows[nrows];
    double *u = NULL;
    if (problem_make(large[k], &p) || !(u = malloc(3 * p.n * sizeof *u))) return 1;
    *r = (row){.m = p.n, .t_dense = NAN, .err = NAN};
    if (timed_apply(&p, "iterative", u, &r->t_iter, &r->t_warm, &r->iters, &r->warm_iters)) return 1;
    r->peak_mb = peak_mb();
    printf("M = %5zu  iterative %8.3f s (%d it.), warm %8.3f s (%d it.), peak %7.0f MB\n", r->m, r->t_iter, r->iters,
           r->t_warm, r->warm_iters, r->peak_mb);
    fflush(stdout);
    free(u);
    problem_free(&p);
    ++nrows;
  }
  for (int k = 0; k < nsmall; ++k) {
    problem p;
    row *r = &rows[nrows];
    double *ud = NULL, *ui = NULL, tw, num = 0, den = 0;
    int itd, itdw;
    if (problem_make(small[k], &p) || !(ud = malloc(3 * p.n * sizeof *ud)) || !(ui = malloc(3 * p.n * sizeof *ui)))
      return 1;
    *r = (row){.m = p.n};
    if (timed_apply(&p, "iterative", ui, &r->t_iter, &r->t_warm, &r->iters, &r->warm_iters)) return 1;
    if (timed_apply(&p, "dense", ud, &r->t_dense, &tw, &itd, &itdw)) return 1;
    for (size_t i = 0; i < 3 * p.n; ++i) num += (ui[i] - ud[i]) * (ui[i] - ud[i]), den += ud[i] * ud[i];
    r->err = sqrt(num / den);
    r->peak_mb = peak_mb();
    printf("M = %5zu  dense %8.3f s, iterative %8.3f s (%d it.), warm %8.3f s (%d it.), dense/iterative %6.1f, "
           "rel. error %.2e\n", r->m, r->t_dense, r->t_iter, r->iters, r->t_warm, r->warm_iters,
           r->t_dense / r->t_iter, r->err);
    fflush(stdout);
    free(ud);
    free(ui);
    problem_free(&p);
    ++nrows;
  }
  problem cp;
  if (problem_make(cli_m, &cp)) return 1;
  /* two threads against one (wall, best of 3, alternating; the same bits) */
  double th_wall[2] = {INFINITY, INFINITY};
  int th_same = 1;
  {
    double *u1 = malloc(3 * cp.n * sizeof *u1), *u2 = malloc(3 * cp.n * sizeof *u2);
    if (!u1 || !u2) return 1;
    for (int r = 0; r < 3; ++r)
      for (int t = 0; t < 2; ++t) {
        const double w = threads_apply(&cp, t + 1, t ? u2 : u1);
        if (w < 0) return fprintf(stderr, "clouds-bench: threaded apply failed\n"), 1;
        th_wall[t] = fmin(th_wall[t], w);
      }
    th_same = !memcmp(u1, u2, 3 * cp.n * sizeof *u1);
    free(u1);
    free(u2);
  }
  printf("one cold apply at M = %zu (wall, best of 3): 1 thread %.3f s, 2 threads %.3f s: %.2fx (%s)\n", cli_m,
         th_wall[0], th_wall[1], th_wall[0] / th_wall[1], th_same ? "the same bits" : "RESULTS DIFFER");
  problem_free(&cp);
  /* rows sorted by M for the table, the exponents and the plot */
  for (int i = 1; i < nrows; ++i)
    for (int j = i; j > 0 && rows[j].m < rows[j - 1].m; --j) {
      const row t = rows[j];
      rows[j] = rows[j - 1];
      rows[j - 1] = t;
    }
  double expo[12];
  for (int i = 0; i < nrows; ++i)
    expo[i] = i ? log(rows[i].t_iter / rows[i - 1].t_iter) / log((double)rows[i].m / (double)rows[i - 1].m) : NAN;
  printf("\n");
  write_table(stdout, rows, expo, nrows);
  if (!out) return 0;

  char path[4096];
  snprintf(path, sizeof path, "%s/clouds.dat", out);
  FILE *fp = fopen(path, "w");
  if (!fp) return fprintf(stderr, "clouds-bench: %s: %s\n", path, strerror(errno)), 1;
  fprintf(fp, "# M dense_cpu_s iterative_cpu_s iterations warm_cpu_s warm_iterations rel_error peak_MB\n");
  for (int i = 0; i < nrows; ++i)
    fprintf(fp, "%zu %.6g %.6g %d %.6g %d %.3g %.1f\n", rows[i].m, rows[i].t_dense, rows[i].t_iter, rows[i].iters,
            rows[i].t_warm, rows[i].warm_iters, rows[i].err, rows[i].peak_mb);
  if (fclose(fp)) return 1;

  ex_gnuplot("hydrofiber-clouds-bench", out, "clouds-cost.gp",
             "set terminal pngcairo size 800,560\nset output 'clouds-cost.png'\n"
             "set logscale xy\nset xlabel 'beads M'\nset ylabel 'CPU seconds of one apply (one core)'\n"
             "set title 'multipole L = 3 + lubrication, clouds of four-bead fibers at 3 d spacing'\n"
             "set key top left\n"
             "plot 'clouds.dat' using 1:2 with linespoints title 'dense', "
             "'' using 1:3 with linespoints title 'iterative (cold: set-up included)', "
             "'' using 1:5 with linespoints title 'iterative (warm start)', "
             "[64:4096] 0.4*(x/256)**2 with lines dashtype 2 title 'M^2', "
             "[64:512] 10*(x/256)**3 with lines dashtype 3 title 'M^3'\n");

  snprintf(path, sizeof path, "%s/clouds-bench.md", out);
  if (!(fp = fopen(path, "w"))) return 1;
  fprintf(fp, "# Clouds of fibers: the multipole evaluator's cost (generated)\n\n");
  fprintf(fp, "Written by `hydrofiber-clouds-bench --out DIR%s` (examples/bench/clouds.c, public API), "
              "`OPENBLAS_NUM_THREADS=%s`, library %s. Do not edit: rerun it. The physics of the clouds "
              "is in docs/clouds.md.\n\n", nlarge > 1 ? " --big" : "", blas ? blas : "(unset)", hf_version_string());
  fprintf(fp, "Clouds of four-bead fibers of the paper's material, centres in a ball for a mean bead spacing "
              "of 3 d, surface gaps >= 0.2 d (seed 1); forces gravity plus a random part of the same size; "
              "multipole L = 3 with lubrication, torque-free velocities (`hf_mobility_apply`), solver "
              "tolerance at its default. CPU seconds of this process, one thread; each apply on a fresh "
              "evaluator (\"cold\", the iterative path's set-up included), then \"warm\": the next apply "
              "with forces changed by 0.1 %%. Relative error: ||u_iterative - u_dense|| / ||u_dense||. "
              "Peak: the process's peak resident memory after that row, rows measured in order of growing "
              "need (the large iterative ones first, then M <= 256 with the dense path).\n\n");
  write_table(fp, rows, expo, nrows);
  fprintf(fp, "\nRotne–Prager apply at M = %zu: M²/(CPU time of one apply, best of 10) = %.3g per second.\n\n",
          rp_m, rate);
  fprintf(fp, "The reference of issue 12 §4, first in the same run: one `hydrofiber mobility --model multipole "
              "--solver iterative --apply FORCES` process at M = %zu (spawn to exit; three processes: %.3f, %.3f, "
              "%.3f s) took at best **%.3f s wall** (%.3f s user + %.3f s sys), peak %.0f MB; one dense Cholesky "
              "of order %d by OpenBLAS (`LAPACKE_dpotrf`, one thread, best of 2) took **%.3f s wall** (%.3f s "
              "CPU): ratio %.2f.\n\n",
          cli_m, runs[0].wall, runs[1].wall, runs[2].wall, cr.wall, cr.user, cr.sys, cr.peak_mb, (int)chol_n,
          chol_wall, chol_cpu, cr.wall / chol_wall);
  fprintf(fp, "Two threads against one (`hf_mobility_set_threads`), one cold apply at M = %zu, wall, best of 3 "
              "alternating: %.3f s against %.3f s, **%.2fx** (%s; the machine has 2 cores and may be shared).\n\n",
          cli_m, th_wall[1], th_wall[0], th_wall[0] / th_wall[1],
          th_same ? "velocities the same bits" : "velocities DIFFER");
  fprintf(fp, "![cost against M](clouds-cost.png)\n");
  if (fclose(fp)) return 1;
  printf("wrote %s/clouds.dat, clouds-bench.md, clouds-cost.png\n", out);
  return 0;
}
