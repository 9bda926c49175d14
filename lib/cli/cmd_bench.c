/* hydrofiber bench mobility: error against run time of the mobility models,
 * and the cost of the multipole evaluator against N and L. Not a test: it
 * prints numbers (ratios against baselines measured in the same run) and
 * writes a Markdown page. */
#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "hydrofiber.h"

#define PI 3.14159265358979323846

static double wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

typedef struct config {
  const char *name;
  size_t n;
  double x[3 * 64];
} config;

/* A straight fiber of nb beads (radius 1 units: bond 2.02 = 1.01 d). */
static void add_fiber(config *c, const double *centre, double theta_deg, double phi_deg, size_t nb, double bond) {
  const double th = theta_deg * PI / 180, ph = phi_deg * PI / 180;
  const double u[3] = {sin(th) * cos(ph), sin(th) * sin(ph), cos(th)};
  for (size_t k = 0; k < nb; k++) {
    const double off = ((double)k - 0.5 * ((double)nb - 1.0)) * bond;
    for (int a = 0; a < 3; a++) c->x[3 * (c->n + k) + a] = centre[a] + off * u[a];
  }
  c->n += nb;
}

static int make_configs(config *cs) {
  int k = 0;
  const double s2[4] = {2.001, 2.01, 2.1, 3.0};
  static const char *names2[4] = {"pair s=2.001", "pair s=2.01", "pair s=2.1", "pair s=3"};
  for (int i = 0; i < 4; i++, k++) {
    memset(&cs[k], 0, sizeof cs[k]);
    cs[k].name = names2[i];
    cs[k].n = 2;
    cs[k].x[3] = s2[i] * 0.6;
    cs[k].x[5] = s2[i] * 0.8;
  }
  /* the paper's S1 and S3 at t = 0, radius 1 units (d = 2) */
  const double o[3] = {0, 0, 0}, s1[3] = {0, -8, 0}, s3[3] = {-11, -5.2, 2};
  memset(&cs[k], 0, sizeof cs[k]);
  cs[k].name = "S1 (8 beads)";
  add_fiber(&cs[k], o, 110, 0, 4, 2.02);
  add_fiber(&cs[k], s1, 110, 0, 4, 2.02);
  k++;
  memset(&cs[k], 0, sizeof cs[k]);
  cs[k].name = "S3 (8 beads)";
  add_fiber(&cs[k], o, 139, 0, 4, 2.02);
  add_fiber(&cs[k], s3, 41, 31, 4, 2.02);
  k++;
  memset(&cs[k], 0, sizeof cs[k]);
  cs[k].name = "chain of 3, gap 0.1a";
  add_fiber(&cs[k], o, 90, 0, 3, 2.1);
  k++;
  memset(&cs[k], 0, sizeof cs[k]);
  cs[k].name = "triangle, gap 0.1a";
  cs[k].n = 3;
  cs[k].x[3] = 2.1;
  cs[k].x[6] = 1.05;
  cs[k].x[7] = 2.1 * sqrt(3.0) / 2;
  k++;
  memset(&cs[k], 0, sizeof cs[k]);
  cs[k].name = "straight chain of 6";
  add_fiber(&cs[k], o, 90, 0, 6, 2.02);
  k++;
  return k;
}

/* Seconds per call of apply (median of 5 batches sized to ~min_time). */
static double time_apply(hf_mobility *m, const config *c, const double *f, double *u, double min_time) {
  int reps = 1;
  for (;;) {
    const double t0 = wall();
    for (int r = 0; r < reps; r++) hf_mobility_apply(m, c->n, c->x, f, u);
    const double dt = wall() - t0;
    if (dt >= min_time / 5 || reps > (1 << 20)) break;
    reps *= 2;
  }
  double t[5];
  for (int b = 0; b < 5; b++) {
    const double t0 = wall();
    for (int r = 0; r < reps; r++) hf_mobility_apply(m, c->n, c->x, f, u);
    t[b] = (wall() - t0) / reps;
  }
  for (int i = 0; i < 5; i++)
    for (int j = i + 1; j < 5; j++)
      if (t[j] < t[i]) {
        double s = t[i];
        t[i] = t[j];
        t[j] = s;
      }
  return t[2];
}

typedef struct model {
  char label[32];
  const char *name;
  int L, lub;
} model;

static hf_mobility *make_model(const model *md) {
  hf_mobility *m = NULL;
  if (hf_mobility_create(&m, md->name, 1.0, 1.0) != HF_OK) return NULL;
  if (md->L > 0 && (hf_mobility_set_order(m, md->L) != HF_OK || hf_mobility_set_lubrication(m, md->lub) != HF_OK)) {
    hf_mobility_destroy(&m);
    return NULL;
  }
  return m;
}

/* Relative error of torque-free sedimentation velocities (equal forces -z). */
static double rel_error(const double *u, const double *ref, size_t n) {
  double e = 0.0, s = 0.0;
  for (size_t i = 0; i < 3 * n; i++) {
    e = fmax(e, fabs(u[i] - ref[i]));
    s = fmax(s, fabs(ref[i]));
  }
  return e / s;
}

static int bench_accuracy(FILE *md, const char *outdir, double min_time) {
  config cs[12];
  const int nc = make_configs(cs);
  model models[20];
  int nm = 0;
  snprintf(models[nm].label, 32, "free");
  models[nm].name = "free", models[nm].L = 0, models[nm].lub = 0, nm++;
  snprintf(models[nm].label, 32, "rp");
  models[nm].name = "rp", models[nm].L = 0, models[nm].lub = 0, nm++;
  for (int lub = 0; lub <= 1; lub++)
    for (int L = 1; L <= 8; L++) {
      snprintf(models[nm].label, 32, "L=%d%s", L, lub ? " lub" : "");
      models[nm].name = "multipole", models[nm].L = L, models[nm].lub = lub, nm++;
    }
  const model refm = {"L=12 lub", "multipole", 12, 1};
  hf_mobility *ref = make_model(&refm);
  if (ref == NULL) return 1;
  static double err[20][12], tim[20][12];
  double f[3 * 64], u[3 * 64], uref[3 * 64];
  for (int c = 0; c < nc; c++) {
    for (size_t i = 0; i < 3 * cs[c].n; i++) f[i] = (i % 3 == 2) ? -1.0 : 0.0;
    if (hf_mobility_apply(ref, cs[c].n, cs[c].x, f, uref) != HF_OK) return 1;
    for (int k = 0; k < nm; k++) {
      hf_mobility *m = make_model(&models[k]);
      if (m == NULL || hf_mobility_apply(m, cs[c].n, cs[c].x, f, u) != HF_OK) {
        fprintf(stderr, "bench: %s failed on %s\n", models[k].label, cs[c].name);
        hf_mobility_destroy(&m);
        return 1;
      }
      err[k][c] = rel_error(u, uref, cs[c].n);
      tim[k][c] = time_apply(m, &cs[c], f, u, min_time);
      hf_mobility_destroy(&m);
    }
    fprintf(stderr, "bench: %s done\n", cs[c].name);
  }
  hf_mobility_destroy(&ref);
  /* table: error (time) per configuration */
  fprintf(md, "| model |");
  for (int c = 0; c < nc; c++) fprintf(md, " %s |", cs[c].name);
  fprintf(md, "\n|---|");
  for (int c = 0; c < nc; c++) fprintf(md, "---|");
  fprintf(md, "\n");
  for (int k = 0; k < nm; k++) {
    fprintf(md, "| %s |", models[k].label);
    for (int c = 0; c < nc; c++) fprintf(md, " %.1e (%.3g us) |", err[k][c], 1e6 * tim[k][c]);
    fprintf(md, "\n");
  }
  /* data for the plot: S1 and S3 columns (indices 4, 5), and the chain of 6 */
  char path[4096];
  snprintf(path, sizeof path, "%s/accuracy-mobility.dat", outdir);
  FILE *dat = fopen(path, "w");
  if (dat) {
    fprintf(dat, "# model err_S1 time_S1 err_S3 time_S3 err_chain6 time_chain6 lub\n");
    for (int k = 0; k < nm; k++)
      fprintf(dat, "\"%s\" %.6e %.6e %.6e %.6e %.6e %.6e %d\n", models[k].label, err[k][4], tim[k][4], err[k][5],
              tim[k][5], err[k][8], tim[k][8], models[k].lub);
    fclose(dat);
  }
  /* recommendation: the cheapest model within 1e-3 relative on every configuration */
  int best = -1;
  for (int k = 0; k < nm; k++) {
    int ok = 1;
    for (int c = 0; c < nc; c++) ok &= err[k][c] <= 1e-3;
    if (ok && (best < 0 || tim[k][4] < tim[best][4])) best = k;
  }
  if (best >= 0)
    fprintf(md, "\nCheapest model within 1e-3 relative error on every configuration: **%s** (%.3g us for S1's 8 beads).\n",
            models[best].label, 1e6 * tim[best][4]);
  return 0;
}

/* Time one dense Cholesky factorisation of an SPD matrix of order n. */
static double time_dpotrf(int n, double min_time) {
  double *A = malloc((size_t)n * n * sizeof *A), *B = malloc((size_t)n * n * sizeof *B);
  if (!A || !B) {
    free(A);
    free(B);
    return NAN;
  }
  uint64_t s = 1;
  for (int i = 0; i < n * n; i++) {
    s = s * 6364136223846793005ULL + 1442695040888963407ULL;
    A[i] = (double)(s >> 11) / 9007199254740992.0 - 0.5;
  }
  /* B = A A^T + n I */
  cblas_dsyrk(CblasRowMajor, CblasUpper, CblasNoTrans, n, n, 1.0, A, n, 0.0, B, n);
  for (int i = 0; i < n; i++) B[i * n + i] += n;
  int reps = 0;
  double t0 = wall(), t;
  do {
    memcpy(A, B, (size_t)n * n * sizeof *A);
    LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', n, A, n);
    reps++;
    t = wall() - t0;
  } while (t < min_time);
  /* subtract the copies */
  t0 = wall();
  for (int r = 0; r < reps; r++) memcpy(A, B, (size_t)n * n * sizeof *A);
  const double tc = wall() - t0;
  free(A);
  free(B);
  return (t - tc) / reps;
}

/* n beads as fibers of 4 on a lattice (spacing 3 d = 6 a), radius 1. */
static void lattice(size_t n, double *x) {
  const size_t nf = (n + 3) / 4;
  const size_t side = (size_t)ceil(sqrt((double)nf));
  size_t b = 0;
  for (size_t f = 0; f < nf && b < n; f++) {
    const double cx = 10.0 * (double)(f % side), cy = 6.0 * (double)(f / side);
    for (int k = 0; k < 4 && b < n; k++, b++) {
      x[3 * b] = cx + (k - 1.5) * 2.02;
      x[3 * b + 1] = cy;
      x[3 * b + 2] = 0.3 * k;
    }
  }
}

static double fit_exponent(const double *xs, const double *ys, int n) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (int i = 0; i < n; i++) {
    const double a = log(xs[i]), b = log(ys[i]);
    sx += a, sy += b, sxx += a * a, sxy += a * b;
  }
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

static int bench_speed(FILE *md, double min_time, size_t nmax) {
  /* S1 at L = 3 with lubrication: evaluation vs one dense factorisation of the same size */
  config cs[12];
  make_configs(cs);
  const config *s1 = &cs[4];
  double f[3 * 64], u[3 * 64];
  for (size_t i = 0; i < 3 * s1->n; i++) f[i] = (i % 3 == 2) ? -1.0 : 0.0;
  const model m3 = {"L=3 lub", "multipole", 3, 1}, m3n = {"L=3", "multipole", 3, 0}, rpm = {"rp", "rp", 0, 0};
  hf_mobility *m = make_model(&m3), *mn = make_model(&m3n), *rp = make_model(&rpm);
  if (!m || !mn || !rp) return 1;
  const double t_lub = time_apply(m, s1, f, u, min_time), t_nolub = time_apply(mn, s1, f, u, min_time);
  const double t_rp = time_apply(rp, s1, f, u, min_time);
  const int nunk = (int)s1->n * 3 * 3 * (3 + 2);
  const double t_fact = time_dpotrf(nunk, min_time);
  fprintf(md,
          "\nS1's 8 beads, torque-free velocities (one call of `hf_mobility_apply`), measured in one run:\n\n"
          "| what | time (us) | ratio to the factorisation |\n|---|---|---|\n"
          "| multipole L = 3 with lubrication | %.1f | %.2f |\n"
          "| multipole L = 3 without lubrication | %.1f | %.2f |\n"
          "| one dense Cholesky (dpotrf) of order %d = 8 x 3L(L+2) | %.1f | 1 |\n"
          "| Rotne-Prager | %.2f | %.4f |\n",
          1e6 * t_lub, t_lub / t_fact, 1e6 * t_nolub, t_nolub / t_fact, nunk, 1e6 * t_fact, 1e6 * t_rp, t_rp / t_fact);
  hf_mobility_destroy(&m);
  hf_mobility_destroy(&mn);
  hf_mobility_destroy(&rp);
  /* cost against N at L = 3 (with lubrication) */
  fprintf(md, "\nCost against the number of beads N (L = 3, lubrication on; fibers of 4 beads on a lattice):\n\n"
              "| N | time per evaluation (ms) |\n|---|---|\n");
  double Ns[8], Ts[8];
  int k = 0;
  hf_mobility *mm = make_model(&m3);
  for (size_t n = 8; n <= nmax && k < 8; n *= 2, k++) {
    config c;
    memset(&c, 0, sizeof c);
    c.name = "lattice";
    c.n = n;
    double *x = malloc(3 * n * sizeof *x), *ff = malloc(3 * n * sizeof *ff), *uu = malloc(3 * n * sizeof *uu);
    lattice(n, x);
    for (size_t i = 0; i < 3 * n; i++) ff[i] = (i % 3 == 2) ? -1.0 : 0.0;
    int reps = 0;
    double t0 = wall(), t;
    do {
      hf_mobility_apply(mm, n, x, ff, uu);
      reps++;
      t = wall() - t0;
    } while (t < min_time);
    Ns[k] = (double)n;
    Ts[k] = t / reps;
    fprintf(md, "| %zu | %.3f |\n", n, 1e3 * Ts[k]);
    fprintf(stderr, "bench: N = %zu done\n", n);
    free(x);
    free(ff);
    free(uu);
  }
  hf_mobility_destroy(&mm);
  if (k >= 3)
    fprintf(md, "\nMeasured exponent (fit of log time on log N over the last three sizes): %.2f\n",
            fit_exponent(Ns + k - 3, Ts + k - 3, 3));
  /* cost against L at N = 8 and N = 32 */
  const size_t nl[2] = {8, 32};
  fprintf(md, "\nCost against the order L (lubrication on):\n\n| L | N = 8 (ms) | N = 32 (ms) |\n|---|---|---|\n");
  double Ls[8], TL[2][8];
  for (int L = 1; L <= 8; L++) {
    Ls[L - 1] = L;
    for (int q = 0; q < 2; q++) {
      const model ml = {"", "multipole", L, 1};
      hf_mobility *h = make_model(&ml);
      const size_t n = nl[q];
      double *x = malloc(3 * n * sizeof *x), *ff = malloc(3 * n * sizeof *ff), *uu = malloc(3 * n * sizeof *uu);
      if (q == 0)
        memcpy(x, s1->x, 3 * n * sizeof *x);
      else
        lattice(n, x);
      for (size_t i = 0; i < 3 * n; i++) ff[i] = (i % 3 == 2) ? -1.0 : 0.0;
      int reps = 0;
      double t0 = wall(), t;
      do {
        hf_mobility_apply(h, n, x, ff, uu);
        reps++;
        t = wall() - t0;
      } while (t < min_time);
      TL[q][L - 1] = t / reps;
      free(x);
      free(ff);
      free(uu);
      hf_mobility_destroy(&h);
    }
    fprintf(md, "| %d | %.3f | %.3f |\n", L, 1e3 * TL[0][L - 1], 1e3 * TL[1][L - 1]);
    fprintf(stderr, "bench: L = %d done\n", L);
  }
  fprintf(md, "\nMeasured exponents in L (fit over L = 4..8): %.2f at N = 8, %.2f at N = 32 (a dense solve of N 3L(L+2) unknowns alone grows like L^6).\n",
          fit_exponent(Ls + 3, TL[0] + 3, 5), fit_exponent(Ls + 3, TL[1] + 3, 5));
  return 0;
}

static void help(FILE *f) {
  fprintf(f,
          "usage: hydrofiber bench mobility [--out DIR] [--min-time S] [--nmax N] [--skip-speed]\n"
          "       hydrofiber bench steppers [--out DIR] [--quick] [--mobility rp|multipole|both] [--t-end T]\n"
          "                                 [--dt-out DT] [--max-run-cpu S] [--no-plot]\n"
          "\n"
          "'bench steppers': work against precision of the steppers on scene S2 (see\n"
          "'hydrofiber bench steppers --help').\n"
          "\n"
          "Error against run time of the mobility models (free, rp, multipole L = 1..8 with\n"
          "and without lubrication) on the configurations of docs/accuracy-mobility.md,\n"
          "against multipole L = 12 with lubrication; then the cost against N and L.\n"
          "Writes DIR/accuracy-mobility.md (default DIR: docs) and DIR/accuracy-mobility.dat,\n"
          "and the plot DIR/accuracy-mobility.png when gnuplot is installed. Run it with\n"
          "OPENBLAS_NUM_THREADS=1 on a quiet machine.\n");
}

static int bench_steppers(int argc, char **argv);

int cmd_bench(int argc, char **argv) {
  if (argc >= 2 && strcmp(argv[1], "steppers") == 0) return bench_steppers(argc, argv);
  if (argc >= 2 && strcmp(argv[1], "long") == 0) return cmd_bench_long(argc - 2, argv + 2);
  if (argc < 2 || strcmp(argv[1], "mobility") != 0) {
    if (argc >= 2 && (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0)) {
      help(stdout);
      return 0;
    }
    fprintf(stderr, "hydrofiber bench: expected 'mobility' or 'steppers' (see --help)\n");
    return 2;
  }
  const char *outdir = "docs";
  double min_time = 0.2, nmax = 128;
  int speed = 1;
  for (int i = 2; i < argc; i++) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      help(stdout);
      return 0;
    }
    if (strcmp(argv[i], "--skip-speed") == 0) {
      speed = 0;
      continue;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, "hydrofiber bench: %s needs a value\n", argv[i]);
      return 2;
    }
    if (strcmp(argv[i], "--out") == 0)
      outdir = argv[++i];
    else if (strcmp(argv[i], "--min-time") == 0) {
      if (!cli_real("--min-time", argv[++i], &min_time)) return 2;
    } else if (strcmp(argv[i], "--nmax") == 0) {
      if (!cli_real("--nmax", argv[++i], &nmax)) return 2;
    } else {
      fprintf(stderr, "hydrofiber bench: unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (cli_output_dir("hydrofiber bench mobility", outdir) != 0) return 1;
  char path[4096];
  snprintf(path, sizeof path, "%s/accuracy-mobility.md", outdir);
  FILE *md = fopen(path, "w");
  if (md == NULL) {
    perror(path);
    return 1;
  }
  const char *threads = getenv("OPENBLAS_NUM_THREADS");
  fprintf(md,
          "# Mobility models: error against run time\n\n"
          "Generated by `hydrofiber bench mobility` (libhydrofiber %s, OPENBLAS_NUM_THREADS=%s). Do not edit;\n"
          "rerun the benchmark instead. Times are medians of repeated calls on a shared machine, so\n"
          "take them to about 20%%.\n\n"
          "Error: the largest deviation of the torque-free sedimentation velocities (equal forces\n"
          "along -z on every bead) from the reference, multipole L = 12 with lubrication (which\n"
          "equals the exact two-sphere result for the pairs), relative to the largest reference\n"
          "velocity. Each cell is error (time per `hf_mobility_apply`). Positions in units of the\n"
          "radius; S1 and S3 are the paper's initial configurations (bond 1.01 d), the chain of 6\n"
          "has the same bond.\n\n",
          hf_version_string(), threads ? threads : "unset");
  int rc = bench_accuracy(md, outdir, min_time);
  if (rc == 0 && speed) rc = bench_speed(md, min_time, (size_t)nmax);
  fclose(md);
  if (rc == 0 && system("gnuplot --version >/dev/null 2>&1") == 0) {
    char cmd[8192];
    snprintf(cmd, sizeof cmd,
             "cd '%s' && gnuplot -e \"set terminal pngcairo size 900,600 noenhanced; set output 'accuracy-mobility.png';"
             " set logscale xy; set grid; set xlabel 'time per evaluation (s)'; set ylabel 'relative error';"
             " set key outside; set title 'Mobility models: error against run time';"
             " plot 'accuracy-mobility.dat' u 3:(\\$2>0?\\$2:1e-16):1 w labels point pt 7 offset 1,0 t 'S1',"
             " '' u 5:(\\$4>0?\\$4:1e-16) w p pt 5 t 'S3', '' u 7:(\\$6>0?\\$6:1e-16) w p pt 9 t 'chain of 6'\"",
             outdir);
    if (system(cmd) != 0) fprintf(stderr, "bench: gnuplot failed\n");
  } else if (rc == 0)
    fprintf(stderr, "bench: gnuplot not found, no plot\n");
  fprintf(stderr, "bench: wrote %s\n", path);
  return rc;
}

/* ---- hydrofiber bench steppers: work against precision on scene S2 ---- */

extern const char demo_scene_S2[];

#define SB_MAXB 64   /* S2 has 8 beads */
#define SB_MAXRUN 40 /* runs per case */
#define SB_NCASE 4   /* rp, multipole; each without and with output times */

enum { SB_RK4, SB_DOPRI5, SB_ROS_ON, SB_ROS_OFF, SB_REF, SB_NCURVE };
static const char *const sb_curve_label[SB_NCURVE] = {"rk4", "dopri5", "ros34pw2 reuse on", "ros34pw2 reuse off",
                                                       "dopri5 reference"};

typedef struct sb_run {
  const char *mob; /* "rp" or "multipole" */
  int curve;       /* SB_* */
  double par;      /* rk4: dt; adaptive steppers: rtol */
  double atol;
  int role;        /* 0: table run, 1: reference, 2: second reference (checks the first) */
  double dt_out;   /* steps also land on its multiples (0: only on t_end) */
  int status;      /* HF_OK, or the failure */
  char why[200];   /* failure text */
  double t_reached, err, wall, cpu;
  size_t steps, rej, fev, mev, mat, reuses, jac, solves;
  double x[3 * SB_MAXB];
} sb_run;

typedef struct sb_opts {
  const char *outdir;
  int quick, mob_mask; /* bit 0: rp, bit 1: multipole */
  double t_end, dt_out, max_cpu; /* dt_out > 0: also the cases with output times */
  int plot;
  int long_run; /* also the S1 long runs (sb_long) */
} sb_opts;

static const char *sb_stepper(int curve) {
  return curve == SB_RK4 ? "rk4" : (curve == SB_ROS_ON || curve == SB_ROS_OFF) ? "ros34pw2" : "dopri5";
}

static double cpu_now(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* atol rule of the whole table (the pair of scene S2: rtol 1e-8, atol 1e-10). */
static double sb_atol(double rtol) { return 1e-2 * rtol; }

static size_t sb_add(sb_run *r, size_t n, const char *mob, int curve, double par, int role) {
  if (n >= SB_MAXRUN) return n;
  const double dt_out = r[0].dt_out; /* set by the caller for the whole case */
  memset(&r[n], 0, sizeof r[n]);
  r[n].dt_out = dt_out;
  r[n].mob = mob;
  r[n].curve = curve;
  r[n].par = par;
  r[n].atol = curve == SB_RK4 ? 0.0 : sb_atol(par);
  r[n].role = role;
  r[n].err = NAN;
  return n + 1;
}

/* The runs of one mobility; references first (the errors need them). The
 * reference is dopri5 at 1e3 x the tightest tolerance of the table, the
 * second reference at 1e2 x: their distance bounds the reference's error. */
static size_t sb_plan(sb_run *r, const char *mob, const sb_opts *o, double dt_out, int refs) {
  size_t n = 0;
  r[0].dt_out = dt_out;
  const int rp = strcmp(mob, "rp") == 0;
  if (o->quick) {
    static const double dt[] = {0.2, 0.1, 0.05}, dtol[] = {1e-4, 1e-6, 1e-8}, rtol[] = {1e-4, 1e-6};
    if (refs) {
      n = sb_add(r, n, mob, SB_REF, 1e-11, 1);
      n = sb_add(r, n, mob, SB_REF, 1e-10, 2);
    }
    for (size_t i = 0; i < 3; i++) n = sb_add(r, n, mob, SB_RK4, dt[i], 0);
    for (size_t i = 0; i < 3; i++) n = sb_add(r, n, mob, SB_DOPRI5, dtol[i], 0);
    for (int c = SB_ROS_ON; c <= SB_ROS_OFF; c++)
      for (size_t i = 0; i < 2; i++) n = sb_add(r, n, mob, c, rtol[i], 0);
    return n;
  }
  /* rk4: the stiff bond modes bound the step (the largest steps are expected
   * to fail); lubrication slows those modes, so multipole allows larger ones. */
  static const double dt_rp[] = {1, 0.5, 0.4, 0.3, 0.25, 0.1, 0.05, 0.025}, dt_mp[] = {4, 3, 2, 1, 0.5, 0.25};
  if (refs) {
    n = sb_add(r, n, mob, SB_REF, 1e-13, 1);
    n = sb_add(r, n, mob, SB_REF, 1e-12, 2);
  }
  const double *dt = rp ? dt_rp : dt_mp;
  const size_t ndt = rp ? sizeof dt_rp / sizeof *dt_rp : sizeof dt_mp / sizeof *dt_mp;
  /* with output times a fixed step longer than dt_out is dt_out: not a new setting */
  for (size_t i = 0; i < ndt; i++)
    if (!(dt_out > 0.0 && dt[i] > dt_out)) n = sb_add(r, n, mob, SB_RK4, dt[i], 0);
  for (int e = 4; e <= 10; e++) n = sb_add(r, n, mob, SB_DOPRI5, pow(10.0, -e), 0);
  for (int c = SB_ROS_ON; c <= SB_ROS_OFF; c++)
    for (int e = 3; e <= 8; e++) n = sb_add(r, n, mob, c, pow(10.0, -e), 0);
  return n;
}

static void sb_execute(sb_run *r, const sb_opts *o) {
  const double dt_out = r->dt_out;
  hf_scene *sc = NULL;
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  const char *msg = "";
  r->status = HF_EINVAL;
  if (hf_scene_create(&sc) != HF_OK) {
    snprintf(r->why, sizeof r->why, "out of memory");
    return;
  }
  int rc = hf_scene_parse_string(sc, demo_scene_S2, "S2");
  if (rc == HF_OK) rc = hf_scene_set(sc, "mobility", r->mob);
  if (rc == HF_OK) rc = hf_scene_build_system(sc, &sys);
  if (rc == HF_OK) rc = hf_scene_build_mobility(sc, &mob);
  if (rc != HF_OK) {
    hf_scene_last_error(sc, &msg);
    goto setup_fail;
  }
  if (hf_system_num_beads(sys) > SB_MAXB) {
    rc = HF_EDIM;
    msg = "too many beads";
    goto setup_fail;
  }
  if ((rc = hf_stepper_create(&st, sb_stepper(r->curve), sys, mob)) != HF_OK) {
    msg = "cannot create the stepper";
    goto setup_fail;
  }
  if (r->curve == SB_RK4)
    rc = hf_stepper_set_dt(st, r->par);
  else
    rc = hf_stepper_set_tolerances(st, r->par, r->atol);
  if (rc == HF_OK && (r->curve == SB_ROS_ON || r->curve == SB_ROS_OFF))
    rc = hf_stepper_set_mobility_reuse(st, r->curve == SB_ROS_ON);
  if (rc != HF_OK) {
    hf_stepper_last_error(st, &msg);
    goto setup_fail;
  }
  /* Our own step loop (as hf_stepper_integrate lands on output times) so that
   * a run can be cut off at its CPU budget. Setup is not timed. */
  const size_t nb = hf_system_num_beads(sys);
  double t = 0.0;
  size_t k = 1;
  const double w0 = wall(), c0 = cpu_now();
  rc = HF_OK;
  while (t < o->t_end) {
    double tmax = o->t_end;
    if (dt_out > 0.0 && (double)k * dt_out < o->t_end) tmax = (double)k * dt_out;
    if ((rc = hf_stepper_step(st, &t, tmax)) != HF_OK) {
      hf_stepper_last_error(st, &msg);
      snprintf(r->why, sizeof r->why, "failed at t = %.4g: %s", t, msg);
      break;
    }
    if (t >= tmax) k++;
    const double *x = hf_system_positions(sys);
    int bad = 0;
    for (size_t i = 0; i < 3 * nb; i++) bad |= !(fabs(x[i]) < 1e8);
    if (bad) {
      rc = HF_EDOMAIN;
      snprintf(r->why, sizeof r->why, "blew up at t = %.4g", t);
      break;
    }
    if ((hf_stepper_num_steps(st) & 63) == 0 && cpu_now() - c0 > o->max_cpu) {
      rc = HF_ESTEP;
      snprintf(r->why, sizeof r->why, "stopped at t = %.4g: CPU budget %.0f s", t, o->max_cpu);
      break;
    }
  }
  r->wall = wall() - w0;
  r->cpu = cpu_now() - c0;
  r->status = rc;
  r->t_reached = t;
  memcpy(r->x, hf_system_positions(sys), 3 * nb * sizeof *r->x);
  r->steps = hf_stepper_num_steps(st);
  r->rej = hf_stepper_num_rejected(st);
  r->fev = hf_stepper_num_force_evals(st);
  r->mev = hf_stepper_num_mobility_evals(st);
  r->mat = hf_stepper_num_mobility_matrices(st);
  r->reuses = hf_stepper_num_mobility_reuses(st);
  r->jac = hf_stepper_num_jacobian_evals(st);
  r->solves = hf_stepper_num_linear_solves(st);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  return;
setup_fail:
  r->status = rc;
  snprintf(r->why, sizeof r->why, "setup failed: %s", msg ? msg : "");
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
}

static void sb_param(const sb_run *r, char *buf, size_t len) {
  if (r->curve == SB_RK4)
    snprintf(buf, len, "dt = %g", r->par);
  else
    snprintf(buf, len, "rtol = %.0e", r->par);
}

static int sb_ok(const sb_run *r) { return r->status == HF_OK && isfinite(r->err); }

static void sb_table(FILE *md, const sb_run *r, size_t n) {
  fprintf(md, "| stepper | setting | error at t_end (d) | wall (s) | CPU (s) | steps | rejected | forces | "
              "mobility evals | of which matrices | reuses | Jacobians | linear solves |\n"
              "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (size_t i = 0; i < n; i++) {
    char p[64], e[240];
    sb_param(&r[i], p, sizeof p);
    if (r[i].status != HF_OK)
      snprintf(e, sizeof e, "**%s**", r[i].why);
    else if (r[i].role == 1)
      snprintf(e, sizeof e, "(reference)");
    else
      snprintf(e, sizeof e, "%.2e%s", r[i].err, r[i].role == 2 ? " (vs reference)" : "");
    fprintf(md, "| %s | %s | %s | %.3g | %.3g | %zu | %zu | %zu | %zu | %zu | %zu | %zu | %zu |\n",
            sb_curve_label[r[i].curve], p, e, r[i].wall, r[i].cpu, r[i].steps, r[i].rej, r[i].fev, r[i].mev, r[i].mat,
            r[i].reuses, r[i].jac, r[i].solves);
  }
}

/* Cheapest run (CPU time) among table runs of the curves in mask with error <= target; -1 if none. */
static int sb_cheapest(const sb_run *r, size_t n, double target, unsigned mask) {
  int best = -1;
  for (size_t i = 0; i < n; i++)
    if (r[i].role == 0 && sb_ok(&r[i]) && r[i].err <= target && (mask >> r[i].curve & 1u) &&
        (best < 0 || r[i].cpu < r[best].cpu))
      best = (int)i;
  return best;
}

static void sb_describe(FILE *md, const sb_run *r) {
  char p[64];
  sb_param(r, p, sizeof p);
  fprintf(md, "**%s at %s** (error %.1e d, CPU %.3g s, wall %.3g s, %zu steps, %zu mobility evaluations)",
          sb_curve_label[r->curve], p, r->err, r->cpu, r->wall, r->steps, r->mev);
}

/* Recommendation sentences computed from the measured table. */
static void sb_recommend(FILE *md, const sb_run *r, size_t n, const char *mob, double ref_err, double t_end) {
  /* 1e-3 d is the goals' requirement; 1e-4 the same with a 10x margin for other scenes */
  static const double targets[4] = {1e-3, 1e-4, 1e-5, 1e-7};
  static const char *const why[4] = {" (the goals' requirement)", " (the requirement with a 10x margin)", "", ""};
  fprintf(md, "\n**%s.**\n\n", mob);
  for (int q = 0; q < 4; q++) {
    const double tg = targets[q];
    fprintf(md, "- error <= %.0e d at t = %g%s: ", tg, t_end, why[q]);
    if (!(ref_err < 0.3 * tg)) {
      fprintf(md, "not decidable here: the reference's own error (%.1e d) is not well below the target.\n", ref_err);
      continue;
    }
    const int b = sb_cheapest(r, n, tg, ~0u);
    if (b < 0) {
      fprintf(md, "no run of the table reaches it.\n");
      continue;
    }
    fprintf(md, "cheapest is ");
    sb_describe(md, &r[b]);
    /* the best of each other stepper, so that the choice can weigh robustness */
    int first = 1;
    for (int c = SB_RK4; c <= SB_ROS_OFF; c++) {
      if (c == r[b].curve) continue;
      const int o = sb_cheapest(r, n, tg, 1u << c);
      if (o < 0) continue;
      fprintf(md, first ? "; the cheapest of the others: " : ", ");
      first = 0;
      char p[64];
      sb_param(&r[o], p, sizeof p);
      fprintf(md, "%s (%s) at %.2g x the CPU time", sb_curve_label[c], p, r[o].cpu / fmax(r[b].cpu, 1e-9));
    }
    int close = 0;
    for (size_t i = 0; i < n; i++)
      if ((int)i != b && r[i].role == 0 && sb_ok(&r[i]) && r[i].err <= tg && r[i].curve != r[b].curve &&
          r[i].cpu <= 1.25 * r[b].cpu)
        close = 1;
    fprintf(md, ".%s\n", close ? " Another stepper is within 25 % of its CPU time, i.e. within the timing noise: "
                                 "compare the mobility evaluations." : "");
  }
}

/* Observations computed from one mobility's table: where dopri5's step is
 * set by stability rather than by the tolerance, and what the reuse saved. */
static void sb_observe(FILE *md, const sb_run *r, size_t n, double t_end) {
  const sb_run *d0 = NULL;
  int flat = 0;
  for (size_t i = 0; i < n; i++)
    if (r[i].role == 0 && r[i].curve == SB_DOPRI5 && sb_ok(&r[i])) {
      if (d0 == NULL) d0 = &r[i];
      if ((double)r[i].steps <= 1.15 * (double)d0->steps) flat = (int)i;
    }
  if (d0 && &r[flat] != d0) {
    const int capped = d0->dt_out > 0.0 && (double)d0->steps <= 1.15 * t_end / d0->dt_out;
    fprintf(md, "\ndopri5 takes about the same number of steps from rtol %.0e to %.0e (%zu to %zu): there its step is\n"
                "bounded by %s, not by the tolerance, so that a looser tolerance saves nothing.\n",
            d0->par, r[flat].par, d0->steps, r[flat].steps,
            capped ? "the output interval" : "the stability of the stiff bond modes");
  }
  double c_on = 0, c_off = 0;
  size_t m_on = 0, m_off = 0, e_on = 0, e_off = 0;
  int pairs = 0;
  for (size_t i = 0; i < n; i++) {
    if (r[i].role != 0 || r[i].curve != SB_ROS_ON || !sb_ok(&r[i])) continue;
    for (size_t j = 0; j < n; j++)
      if (r[j].role == 0 && r[j].curve == SB_ROS_OFF && sb_ok(&r[j]) && r[j].par == r[i].par) {
        c_on += r[i].cpu, c_off += r[j].cpu, m_on += r[i].mat, m_off += r[j].mat, e_on += r[i].mev, e_off += r[j].mev;
        pairs++;
      }
  }
  size_t old_used = 0;
  for (size_t i = 0; i < n; i++)
    if (r[i].curve == SB_ROS_ON && r[i].reuses > r[i].mat) old_used += r[i].reuses - r[i].mat;
  if (pairs > 0)
    fprintf(md, "\nros34pw2, mobility reuse on against off, summed over the %d tolerances: %zu against %zu dense matrices,\n"
                "%zu against %zu mobility evaluations (matrices and applies), %.3g against %.3g s of CPU; %zu stage\n"
                "velocities were served by an older matrix (the rest of the saving is in W only).\n",
            pairs, m_on, m_off, e_on, e_off, c_on, c_off, old_used);
}

/* Where the CLI's current defaults (a fresh scene's keys) stand in the table. */
static void sb_defaults(FILE *md, sb_run *const runs[SB_NCASE], const size_t nrun[SB_NCASE], const char *const title[SB_NCASE]) {
  hf_scene *sc = NULL;
  char stp[32] = "", rt[32] = "", at[32] = "", mb[32] = "", od[32] = "", lb[32] = "";
  if (hf_scene_create(&sc) != HF_OK) return;
  const int ok = hf_scene_get(sc, "stepper", stp, sizeof stp) == HF_OK && hf_scene_get(sc, "rtol", rt, sizeof rt) == HF_OK &&
                 hf_scene_get(sc, "atol", at, sizeof at) == HF_OK && hf_scene_get(sc, "mobility", mb, sizeof mb) == HF_OK &&
                 hf_scene_get(sc, "order", od, sizeof od) == HF_OK && hf_scene_get(sc, "lubrication", lb, sizeof lb) == HF_OK;
  hf_scene_destroy(&sc);
  if (!ok) return;
  const double rtol = strtod(rt, NULL), atol = strtod(at, NULL);
  int nfound = 0;
  fprintf(md, "\nThe CLI's current defaults (a scene without run keys): mobility %s (order %s, lubrication %s), "
              "stepper %s, rtol %.3g, atol %.3g%s. That setting in the tables:",
          mb, od, lb, stp, rtol, atol, fabs(atol - sb_atol(rtol)) <= 1e-6 * atol ? "" : " (not the table's atol = 1e-2 rtol)");
  for (int m = 0; m < SB_NCASE; m++)
    for (size_t i = 0; i < nrun[m]; i++) {
      const sb_run *r = &runs[m][i];
      if (r->role != 0 || strcmp(sb_stepper(r->curve), stp) != 0 || r->curve == SB_ROS_OFF ||
          !(fabs(r->par - rtol) <= 1e-6 * rtol))
        continue;
      fprintf(md, "%s %s: error %s%.1e d at CPU %.3g s", nfound++ ? ";" : "", title[m], sb_ok(r) ? "" : "(failed) ", r->err,
              r->cpu);
      const int b = sb_cheapest(runs[m], nrun[m], 1e-3, ~0u);
      if (b >= 0) fprintf(md, ", %.2g x the cheapest run within 1e-3 d", r->cpu / fmax(runs[m][b].cpu, 1e-9));
    }
  fprintf(md, "%s\n", nfound ? "." : " none (not a setting of the tables).");
}

static void sb_machine(FILE *md) {
  char cpu_model[256] = "unknown";
  FILE *f = fopen("/proc/cpuinfo", "r");
  if (f) {
    char line[512];
    while (fgets(line, sizeof line, f))
      if (strncmp(line, "model name", 10) == 0) {
        const char *c = strchr(line, ':');
        if (c) {
          c++;
          while (*c == ' ' || *c == '\t') c++;
          snprintf(cpu_model, sizeof cpu_model, "%s", c);
          cpu_model[strcspn(cpu_model, "\n")] = '\0';
        }
        break;
      }
    fclose(f);
  }
  char date[64] = "?";
  const time_t now = time(NULL);
  struct tm tmv;
  if (gmtime_r(&now, &tmv)) strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", &tmv);
  const char *threads = getenv("OPENBLAS_NUM_THREADS");
  fprintf(md,
          "Machine: %ld online processors, CPU \"%s\", OPENBLAS_NUM_THREADS=%s; %s; libhydrofiber %s.\n\n",
          sysconf(_SC_NPROCESSORS_ONLN), cpu_model, threads ? threads : "unset", date, hf_version_string());
}

/* Data file: one block (two blank lines apart) per mobility and curve, so
 * that gnuplot's `index` selects a curve. Returns the number of blocks; the
 * block index of (mobility m, curve c) goes to blk[m][c] (-1: none). */
static int sb_write_dat(FILE *dat, sb_run *const runs[SB_NCASE], const size_t nrun[SB_NCASE], int blk[SB_NCASE][SB_NCURVE]) {
  fprintf(dat, "# hydrofiber bench steppers: scene S2, error of the bead positions at t_end against the reference\n"
               "# columns: mobility stepper reuse role dt_or_rtol atol status err_d wall_s cpu_s steps rejected "
               "force_evals mobility_evals matrices reuses jacobians solves t_reached dt_out\n"
               "# role: run (table), ref (the reference), refcheck (second reference; err = its distance from ref)\n"
               "# dt_out: steps also land on its multiples (0: only on t_end); such runs use the dt_out = 0 reference\n");
  int nb = 0;
  for (int m = 0; m < SB_NCASE; m++)
    for (int c = 0; c < SB_NCURVE; c++) {
      blk[m][c] = -1;
      int any = 0;
      for (size_t i = 0; i < nrun[m]; i++) {
        const sb_run *r = &runs[m][i];
        if (r->curve != c) continue;
        if (!any) {
          if (nb > 0) fprintf(dat, "\n\n");
          fprintf(dat, "# block %d: %s %s dt_out %g\n", nb, r->mob, sb_curve_label[c], r->dt_out);
          blk[m][c] = nb++;
          any = 1;
        }
        fprintf(dat, "%s %s %s %s %.6e %.6e %s %.6e %.6e %.6e %zu %zu %zu %zu %zu %zu %zu %zu %.6e %g\n", r->mob,
                sb_stepper(c), c == SB_ROS_ON ? "on" : c == SB_ROS_OFF ? "off" : "-",
                r->role == 0 ? "run" : r->role == 1 ? "ref" : "refcheck", r->par, r->atol,
                r->status == HF_OK ? "ok" : "failed", r->role == 1 ? 0.0 : r->err, r->wall, r->cpu, r->steps,
                r->rej, r->fev, r->mev, r->mat, r->reuses, r->jac, r->solves, r->t_reached, r->dt_out);
      }
    }
  return nb;
}

static void sb_plot(const char *outdir, const char *const title[SB_NCASE], const size_t nrun[SB_NCASE],
                    int blk[SB_NCASE][SB_NCURVE]) {
  if (system("gnuplot --version >/dev/null 2>&1") != 0) {
    fprintf(stderr, "bench: gnuplot not found, no plot\n");
    return;
  }
  char cmd[4200];
  snprintf(cmd, sizeof cmd, "cd '%s' && gnuplot", outdir);
  FILE *g = popen(cmd, "w");
  if (g == NULL) return;
  int np = 0;
  for (int m = 0; m < SB_NCASE; m++) np += nrun[m] > 0;
  if (np == 0) np = 1;
  /* one row per case: error against wall time (as asked) and against CPU time (less noisy on shared cores) */
  fprintf(g, "set terminal pngcairo size 1400,%d noenhanced\nset output 'accuracy-steppers.png'\n"
             "set datafile missing 'nan'\nset logscale xy\nset autoscale xfix\nset grid\nset format y '%%.0e'\n"
             "set ylabel 'max bead position error at t_end (d)'\n"
             "set key bottom left\nset multiplot layout %d,2\n",
          450 * np, np);
  static const int pt[4] = {7, 5, 9, 11};
  for (int m = 0; m < SB_NCASE; m++) {
    if (nrun[m] == 0) continue;
    for (int col = 0; col < 2; col++) {
      fprintf(g, "set title 'S2, %s'\nset xlabel '%s time of the run (s)'\nplot", title[m], col ? "CPU" : "wall");
      for (int c = SB_RK4; c <= SB_ROS_OFF; c++) {
        if (blk[m][c] < 0) continue;
        /* failed runs have err nan and drop out; error 0 cannot occur off the reference */
        fprintf(g, " 'accuracy-steppers.dat' index %d u %d:(strcol(7) eq \"ok\" ? $8 : 1/0) w lp pt %d t '%s',",
                blk[m][c], col ? 10 : 9, pt[c], sb_curve_label[c]);
      }
      fprintf(g, " 1e-3 w l dt 2 lc 'black' t 'requirement 1e-3 d'\n");
    }
  }
  fprintf(g, "unset multiplot\n");
  if (pclose(g) != 0) fprintf(stderr, "bench: gnuplot failed\n");
}

static void sb_help(FILE *f) {
  fprintf(f,
          "usage: hydrofiber bench steppers [--out DIR] [--quick] [--mobility rp|multipole|both]\n"
          "                                 [--t-end T] [--dt-out DT] [--max-run-cpu S] [--no-plot]\n"
          "                                 [--no-long]\n"
          "\n"
          "Work against precision of the steppers on scene S2: rk4 at several fixed steps, dopri5\n"
          "at rtol 1e-4..1e-10 and ros34pw2 at rtol 1e-3..1e-8 with mobility reuse on and off\n"
          "(atol = 1e-2 rtol), under Rotne-Prager and multipole L = 3 with lubrication. Error:\n"
          "the largest bead position distance (d) at t_end from a dopri5 reference at rtol 1e-13,\n"
          "itself checked against dopri5 at 1e-12. Writes DIR/accuracy-steppers.md, .dat and .png\n"
          "(gnuplot). With the multipole mobility it also runs S1's long run to contact (the paper's\n"
          "long runs) with dopri5 and ros34pw2 at several tolerances: the part of the work the S2\n"
          "window does not show, and the reason for the CLI's defaults. Run it with\n"
          "OPENBLAS_NUM_THREADS=1; about 9 min of CPU in full.\n"
          "\n"
          "  --out DIR          output directory (default docs)\n"
          "  --quick            a few cheap runs under rp to t_end = 50 (a test of the program)\n"
          "  --mobility M       rp, multipole or both (default both; --quick: rp)\n"
          "  --t-end T          end time in tau (default 1500; --quick: 50)\n"
          "  --dt-out DT        second table per mobility with steps landing on every multiple of\n"
          "                     DT, as 'hydrofiber run' does with dense output off (default 1; 0: no such\n"
          "                     table; --quick: 0)\n"
          "  --max-run-cpu S    stop (and report) a run after S seconds of CPU (default 300)\n"
          "  --no-plot          do not call gnuplot\n"
          "  --no-long          leave out the S1 long runs\n");
}

static int sb_main(const sb_opts *op, sb_run *const runs[SB_NCASE], int argc, char **argv);

static int bench_steppers(int argc, char **argv) {
  sb_opts o = {"docs", 0, 3, NAN, NAN, 300.0, 1, 1};
  int mob_set = 0;
  for (int i = 2; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      sb_help(stdout);
      return 0;
    }
    if (strcmp(a, "--quick") == 0) {
      o.quick = 1;
      continue;
    }
    if (strcmp(a, "--no-plot") == 0) {
      o.plot = 0;
      continue;
    }
    if (strcmp(a, "--no-long") == 0) {
      o.long_run = 0;
      continue;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, "hydrofiber bench steppers: %s needs a value (or is unknown; see --help)\n", a);
      return 2;
    }
    const char *v = argv[++i];
    if (strcmp(a, "--out") == 0)
      o.outdir = v;
    else if (strcmp(a, "--mobility") == 0) {
      mob_set = 1;
      if (strcmp(v, "rp") == 0)
        o.mob_mask = 1;
      else if (strcmp(v, "multipole") == 0)
        o.mob_mask = 2;
      else if (strcmp(v, "both") == 0)
        o.mob_mask = 3;
      else {
        fprintf(stderr, "hydrofiber bench steppers: --mobility takes rp, multipole or both\n");
        return 2;
      }
    } else if (strcmp(a, "--t-end") == 0) {
      if (!cli_real(a, v, &o.t_end)) return 2;
      if (!(o.t_end > 0.0)) {
        fprintf(stderr, "hydrofiber bench steppers: --t-end must be > 0\n");
        return 2;
      }
    } else if (strcmp(a, "--dt-out") == 0) {
      if (!cli_real(a, v, &o.dt_out)) return 2;
      if (o.dt_out < 0.0) {
        fprintf(stderr, "hydrofiber bench steppers: --dt-out must be >= 0\n");
        return 2;
      }
    } else if (strcmp(a, "--max-run-cpu") == 0) {
      if (!cli_real(a, v, &o.max_cpu)) return 2;
    } else {
      fprintf(stderr, "hydrofiber bench steppers: unknown option %s\n", a);
      return 2;
    }
  }
  /* the pages are written after minutes of runs: check the folder first */
  if (cli_output_dir("hydrofiber bench steppers", o.outdir) != 0) return 1;
  if (o.quick && !mob_set) o.mob_mask = 1;
  if (isnan(o.t_end)) o.t_end = o.quick ? 50.0 : 1500.0;
  if (isnan(o.dt_out)) o.dt_out = o.quick ? 0.0 : 1.0;
  sb_run *runs[SB_NCASE];
  int okm = 1;
  for (int k = 0; k < SB_NCASE; k++) okm &= (runs[k] = calloc(SB_MAXRUN, sizeof(sb_run))) != NULL;
  const int rc = okm ? sb_main(&o, runs, argc, argv) : 1;
  for (int k = 0; k < SB_NCASE; k++) free(runs[k]);
  return rc;
}

/* Cases: k = 2 m + q, mobility m (rp, multipole), q = 0 steps land only on
 * t_end, q = 1 also on every multiple of dt_out (the reference of q = 0 serves
 * both, since they approximate the same solution). */
/* The paper's long run (S1 to contact, multipole L = 3 + lubrication, steps
 * landing every 10 tau like `hydrofiber paper`'s long runs): the part of the
 * work the S2 window above does not show, and what the CLI defaults are for. */
static void sb_long(FILE *md, const sb_run *mp, size_t nmp) {
  extern const char demo_scene_S1[];
  typedef struct lsetting { const char *stepper, *rtol, *atol; } lsetting;
  static const lsetting set[] = {{"dopri5", "1e-6", "1e-8"},  {"dopri5", "1e-8", "1e-10"}, {"ros34pw2", "1e-5", "1e-7"},
                                 {"ros34pw2", "1e-6", "1e-8"}, {"ros34pw2", "1e-7", "1e-9"}};
  enum { NL = sizeof set / sizeof set[0] };
  bench_long_result r[NL];
  for (int i = 0; i < NL; i++) {
    const char *kv[] = {"stepper", set[i].stepper, "rtol", set[i].rtol, "atol", set[i].atol, NULL};
    bench_long_run(demo_scene_S1, kv, 40000.0, 1.005, 10.0, &r[i]);
    fprintf(stderr, "bench: S1 long run %s %s: t = %.3f, %.3g s CPU, %zu steps\n", set[i].stepper, set[i].rtol, r[i].t,
            r[i].cpu, r[i].steps);
  }
  fprintf(md, "\n## The paper's long run (why the defaults)\n\n"
              "Scene S1 from t = 0 until the closest end beads are 1.005 d apart (the paper's long runs, about\n"
              "18 000 tau), multipole L = 3 with lubrication, as `hydrofiber run` does it (dense output: the\n"
              "output times do not shorten the steps), one run each:\n\n"
              "| stepper | rtol, atol | contact time (tau) | CPU (s) | wall (s) | steps | rejected | mobility evals | of which matrices |\n"
              "|---|---|---|---|---|---|---|---|---|\n");
  int best = -1;
  for (int i = 0; i < NL; i++) {
    fprintf(md, "| %s | %s, %s | %s%.3f | %.2f | %.2f | %zu | %zu | %zu | %zu |\n", set[i].stepper, set[i].rtol,
            set[i].atol, r[i].status == HF_OK && r[i].stop == HF_STOP_EVENT ? "" : "not reached, t = ", r[i].t, r[i].cpu,
            r[i].wall, r[i].steps, r[i].rejected, r[i].mobility, r[i].matrices);
  }
  /* S2's error at t_end of ros34pw2 (reuse on) at rtol 1e-5 and 1e-6, from the multipole table */
  double e5 = NAN, e6 = NAN;
  for (size_t i = 0; i < nmp; i++)
    if (mp[i].curve == SB_ROS_ON && mp[i].role == 0) {
      if (fabs(mp[i].par / 1e-5 - 1.0) < 1e-9) e5 = mp[i].err;
      if (fabs(mp[i].par / 1e-6 - 1.0) < 1e-9) e6 = mp[i].err;
    }
  const double tref = r[1].t;
  for (int i = 0; i < NL; i++)
    if (r[i].status == HF_OK && r[i].stop == HF_STOP_EVENT && fabs(r[i].t - tref) <= 0.1 &&
        (best < 0 || r[i].cpu < r[best].cpu))
      best = i;
  if (best >= 0 && r[1].status == HF_OK)
    fprintf(md,
            "\nThe cheapest setting whose contact time is within 0.1 tau of dopri5 at rtol 1e-8 is **%s at rtol %s**\n"
            "(%.2f s CPU, %.1f x faster than dopri5 at 1e-8, %.1f x faster than dopri5 at 1e-6). dopri5 takes about\n"
            "the same number of steps at rtol 1e-6 and 1e-8 (%zu and %zu): over the slow approach its step is held at\n"
            "~3 tau by the stability of the bond modes, whatever the tolerance, while ros34pw2 (L-stable, linearly\n"
            "implicit) takes steps set by accuracy. The scene files and the CLI default to **ros34pw2 at\n"
            "rtol 1e-6, atol 1e-8**: on S2 at t = 1500 (multipole table above) its error is %.1e d at rtol 1e-6\n"
            "and %.1e d at rtol 1e-5 (ros34pw2's error is 100-300 x its rtol), so 1e-6 is the loosest tolerance\n"
            "that meets the 1e-3 d requirement with a 10x margin. Over the short window alone dopri5 at rtol\n"
            "1e-5 is cheaper (recommendations above): choose it for runs of a few hundred tau. ros34pw2\n"
            "factorises a dense 3M x 3M matrix a step (M beads); docs/guide.md (section 4) measures where that\n"
            "starts to matter under rp (it still wins at 500 beads: the bonds hold dopri5 to tiny steps).\n",
            set[best].stepper, set[best].rtol, r[best].cpu, r[1].cpu / r[best].cpu, r[0].cpu / r[best].cpu, r[0].steps,
            r[1].steps, e6, e5);
}

static int sb_main(const sb_opts *op, sb_run *const runs[SB_NCASE], int argc, char **argv) {
  const sb_opts o = *op;
  const char *const mobs[2] = {"rp", "multipole"};
  char title[SB_NCASE][160];
  const char *tp[SB_NCASE];
  for (int k = 0; k < SB_NCASE; k++) {
    if (k % 2)
      snprintf(title[k], sizeof title[k], "%s, steps landing on every %g tau", k / 2 ? "multipole L = 3 + lubrication"
                                                                                     : "Rotne-Prager (rp)", o.dt_out);
    else
      snprintf(title[k], sizeof title[k], "%s", k / 2 ? "multipole L = 3 + lubrication" : "Rotne-Prager (rp)");
    tp[k] = title[k];
  }
  size_t nrun[SB_NCASE] = {0, 0, 0, 0};
  double ref_err[SB_NCASE] = {NAN, NAN, NAN, NAN};
  const double c_all = cpu_now(), w_all = wall();
  size_t nb = 0;
  {
    hf_scene *sc = NULL;
    if (hf_scene_create(&sc) != HF_OK || hf_scene_parse_string(sc, demo_scene_S2, "S2") != HF_OK) return 1;
    hf_system *sys = NULL;
    if (hf_scene_build_system(sc, &sys) != HF_OK) return 1;
    nb = hf_system_num_beads(sys);
    hf_system_destroy(&sys);
    hf_scene_destroy(&sc);
  }
  for (int m = 0; m < SB_NCASE; m++) {
    if (!(o.mob_mask >> (m / 2) & 1) || (m % 2 && !(o.dt_out > 0.0))) continue;
    sb_run *r = runs[m];
    const sb_run *ref = runs[m - m % 2];
    nrun[m] = sb_plan(r, mobs[m / 2], &o, m % 2 ? o.dt_out : 0.0, m % 2 == 0);
    ref_err[m] = ref_err[m - m % 2];
    for (size_t i = 0; i < nrun[m]; i++) {
      sb_execute(&r[i], &o);
      if (r[i].status == HF_OK && r[i].role == 2)
        r[i].err = ref_err[m] = bench_max_bead_distance(r[i].x, ref->x, nb);
      else if (r[i].status == HF_OK && r[i].role == 0)
        r[i].err = bench_max_bead_distance(r[i].x, ref->x, nb);
      char p[64];
      sb_param(&r[i], p, sizeof p);
      fprintf(stderr, "bench: %s %s %s: error %.2e, %.3g s CPU, %zu steps%s%s\n", tp[m], sb_curve_label[r[i].curve],
              p, r[i].err, r[i].cpu, r[i].steps, r[i].status == HF_OK ? "" : "; ", r[i].status == HF_OK ? "" : r[i].why);
      if (r[i].role == 1 && r[i].status != HF_OK) {
        fprintf(stderr, "bench: the reference run failed; no errors can be measured\n");
        return 1;
      }
    }
  }
  const double c_total = cpu_now() - c_all, w_total = wall() - w_all;
  char path[4200];
  snprintf(path, sizeof path, "%s/accuracy-steppers.dat", o.outdir);
  FILE *dat = fopen(path, "w");
  if (dat == NULL) {
    perror(path);
    return 1;
  }
  int blk[SB_NCASE][SB_NCURVE];
  sb_write_dat(dat, runs, nrun, blk);
  fclose(dat);
  snprintf(path, sizeof path, "%s/accuracy-steppers.md", o.outdir);
  FILE *md = fopen(path, "w");
  if (md == NULL) {
    perror(path);
    return 1;
  }
  fprintf(md, "# Steppers: error against work on scene S2\n\nGenerated by\n\n    OPENBLAS_NUM_THREADS=%s hydrofiber",
          getenv("OPENBLAS_NUM_THREADS") ? getenv("OPENBLAS_NUM_THREADS") : "1");
  for (int i = 0; i < argc; i++) fprintf(md, " %s", argv[i]);
  fprintf(md, "\n\n(`hydrofiber bench steppers`, lib/cli/cmd_bench.c). Do not edit; rerun it instead.\n");
  if (o.quick) fprintf(md, "\n**This is a --quick run (a test of the program), not the measurement.**\n");
  fprintf(md, "\n");
  sb_machine(md);
  fprintf(md,
          "Scene S2 of the paper (`examples/scenes/S2.scene`: two fibers of 4 beads, d = 1, tau units, FENE\n"
          "bonds k = 14.544, window 0.01 d) from t = 0 to t_end = %g tau with each stepper. **Error**: the\n"
          "largest distance over the %zu beads between the position at t_end and that of the reference run, in\n"
          "units of d. Adaptive runs use atol = 1e-2 rtol (the ratio of the scenes' own atol / rtol); their\n"
          "first step is chosen automatically. %s\n\n"
          "The **reference** for each mobility is dopri5 at rtol 1e3 times tighter than the tightest tolerance\n"
          "of the table; a second reference 10 times looser estimates its error (the distance between the\n"
          "two; the true error of the tighter one is, for a converging method, smaller). Counts are from the\n"
          "`hf_stepper_num_*` functions: mobility evaluations are applies plus dense matrices (ros34pw2);\n"
          "\"reuses\" are velocities computed from a dense matrix instead of an apply (the matrix just evaluated\n"
          "at a step start, or, with reuse on, an older one). A run that fails (a step\n"
          "refused by the force or mobility evaluation, which for a fixed-step stepper ends the run) is\n"
          "reported with the time it reached.\n\n"
          "**Our accuracy requirement** (goals): the bead positions at t = 1500 tau within **1e-3 d** of the\n"
          "reference. The recommendations at the end are for that error (also with a 10x margin) and for\n"
          "two stricter ones.\n\n"
          "**Timing noise**: each configuration ran once on a machine with 2 shared cores, so wall times\n"
          "carry other processes' load; CPU time (CLOCK_PROCESS_CPUTIME_ID, one OpenBLAS thread) is the\n"
          "steadier measure and the one the recommendations use. Take both to about 20 %%; the mobility\n"
          "evaluation counts are exact. The whole bench took %.0f s of CPU (%.0f s wall).\n",
          o.t_end, nb,
          o.dt_out > 0.0 ? "Each mobility has two tables: steps landing only on t_end (the steppers' own\n"
                           "work against precision, and what `hydrofiber run` costs: with dense output, the default\n"
                           "of the adaptive steppers, output times are interpolated and do not shorten the steps), and\n"
                           "steps also landing on every output time (dense output off, `hf_stepper_set_dense_output`;\n"
                           "the interval is in the table's title), which caps steps longer than it; the second uses\n"
                           "the first's reference."
                         : "Steps land only on t_end, as in `hydrofiber run` with dense output (the default of the\n"
                           "adaptive steppers: output times are interpolated).",
          c_total, w_total);
  for (int m = 0; m < SB_NCASE; m++) {
    if (nrun[m] == 0) continue;
    const sb_run *ref = runs[m - m % 2];
    fprintf(md, "\n## %s\n\nReference: dopri5 at rtol %.0e%s, estimated error %.1e d (distance from dopri5 at rtol %.0e).\n\n",
            tp[m], ref[0].par, m % 2 ? " without output times (the table above)" : "", ref_err[m], ref[1].par);
    sb_table(md, runs[m], nrun[m]);
    sb_observe(md, runs[m], nrun[m], o.t_end);
  }
  fprintf(md, "\n![error against wall and CPU time](accuracy-steppers.png)\n\n"
              "Work-precision plot, log-log: error against wall time (left) and CPU time (right), one row per\n"
              "table, one curve per stepper (rk4 by step, the adaptive ones by tolerance); failed runs are\n"
              "absent from it (they are in the tables).\n");
  fprintf(md, "\n## Recommendation (computed from the tables above)\n\n"
              "For each mobility and target error, the table run with the least CPU time whose error at t_end\n"
              "is at most the target, and the cheapest run of each other stepper that reaches it.\n");
  for (int m = 0; m < SB_NCASE; m++)
    if (nrun[m]) sb_recommend(md, runs[m], nrun[m], tp[m], ref_err[m], o.t_end);
  sb_defaults(md, runs, nrun, tp);
  if (!o.quick && (o.mob_mask & 2) && o.long_run) sb_long(md, runs[2], nrun[2]);
  fclose(md);
  if (o.plot) sb_plot(o.outdir, tp, nrun, blk);
  fprintf(stderr, "bench: wrote %s (%.0f s CPU)\n", path, c_total);
  return 0;
}
