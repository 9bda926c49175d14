/* hf-bench mobility: error against run time of the mobility models, and the
 * cost of the multipole evaluator against N and L. Not a test: it prints
 * numbers (ratios against baselines measured in the same run) and writes a
 * Markdown page. */
#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <hydrofiber.h>

#include "bench.h"
#include "example.h"

#define PI 3.14159265358979323846

#define PROG "hf-bench mobility"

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
    const double t0 = ex_wall();
    for (int r = 0; r < reps; r++) hf_mobility_apply(m, c->n, c->x, f, u);
    const double dt = ex_wall() - t0;
    if (dt >= min_time / 5 || reps > (1 << 20)) break;
    reps *= 2;
  }
  double t[5];
  for (int b = 0; b < 5; b++) {
    const double t0 = ex_wall();
    for (int r = 0; r < reps; r++) hf_mobility_apply(m, c->n, c->x, f, u);
    t[b] = (ex_wall() - t0) / reps;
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
        fprintf(stderr, PROG ": %s failed on %s\n", models[k].label, cs[c].name);
        hf_mobility_destroy(&m);
        return 1;
      }
      err[k][c] = rel_error(u, uref, cs[c].n);
      tim[k][c] = time_apply(m, &cs[c], f, u, min_time);
      hf_mobility_destroy(&m);
    }
    fprintf(stderr, PROG ": %s done\n", cs[c].name);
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
  double t0 = ex_wall(), t;
  do {
    memcpy(A, B, (size_t)n * n * sizeof *A);
    LAPACKE_dpotrf(LAPACK_ROW_MAJOR, 'U', n, A, n);
    reps++;
    t = ex_wall() - t0;
  } while (t < min_time);
  /* subtract the copies */
  t0 = ex_wall();
  for (int r = 0; r < reps; r++) memcpy(A, B, (size_t)n * n * sizeof *A);
  const double tc = ex_wall() - t0;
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
    double t0 = ex_wall(), t;
    do {
      hf_mobility_apply(mm, n, x, ff, uu);
      reps++;
      t = ex_wall() - t0;
    } while (t < min_time);
    Ns[k] = (double)n;
    Ts[k] = t / reps;
    fprintf(md, "| %zu | %.3f |\n", n, 1e3 * Ts[k]);
    fprintf(stderr, PROG ": N = %zu done\n", n);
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
      double t0 = ex_wall(), t;
      do {
        hf_mobility_apply(h, n, x, ff, uu);
        reps++;
        t = ex_wall() - t0;
      } while (t < min_time);
      TL[q][L - 1] = t / reps;
      free(x);
      free(ff);
      free(uu);
      hf_mobility_destroy(&h);
    }
    fprintf(md, "| %d | %.3f | %.3f |\n", L, 1e3 * TL[0][L - 1], 1e3 * TL[1][L - 1]);
    fprintf(stderr, PROG ": L = %d done\n", L);
  }
  fprintf(md, "\nMeasured exponents in L (fit over L = 4..8): %.2f at N = 8, %.2f at N = 32 (a dense solve of N 3L(L+2) unknowns alone grows like L^6).\n",
          fit_exponent(Ls + 3, TL[0] + 3, 5), fit_exponent(Ls + 3, TL[1] + 3, 5));
  return 0;
}

static void help(FILE *f) {
  fprintf(f,
          "usage: hf-bench mobility [--out DIR] [--min-time S] [--nmax N] [--skip-speed]\n"
          "       hf-bench steppers [--out DIR] [--quick] [--mobility rp|multipole|both] [--t-end T]\n"
          "                                 [--dt-out DT] [--max-run-cpu S] [--no-plot]\n"
          "\n"
          "'bench steppers': work against precision of the steppers on scene S2 (see\n"
          "'hf-bench steppers --help').\n"
          "\n"
          "Error against run time of the mobility models (free, rp, multipole L = 1..8 with\n"
          "and without lubrication) on the configurations of docs/accuracy-mobility.md,\n"
          "against multipole L = 12 with lubrication; then the cost against N and L.\n"
          "Writes DIR/accuracy-mobility.md (default DIR: hf-bench-out; docs only when named) and DIR/accuracy-mobility.dat,\n"
          "and the plot DIR/accuracy-mobility.png when gnuplot is installed. Run it with\n"
          "OPENBLAS_NUM_THREADS=1 on a quiet machine.\n");
}

int bench_mobility(int argc, char **argv) {
  const char *outdir = "hf-bench-out"; /* never docs/ unless named */
  double min_time = 0.2, nmax = 128;
  int speed = 1;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      help(stdout);
      return 0;
    }
    if (strcmp(argv[i], "--skip-speed") == 0) {
      speed = 0;
      continue;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, PROG ": %s needs a value\n", argv[i]);
      return 2;
    }
    if (strcmp(argv[i], "--out") == 0)
      outdir = argv[++i];
    else if (strcmp(argv[i], "--min-time") == 0) {
      if (!ex_real(PROG, "--min-time", argv[++i], &min_time)) return 2;
    } else if (strcmp(argv[i], "--nmax") == 0) {
      if (!ex_real(PROG, "--nmax", argv[++i], &nmax)) return 2;
    } else {
      fprintf(stderr, PROG ": unknown option %s\n", argv[i]);
      return 2;
    }
  }
  if (ex_output_dir(PROG, outdir) != 0) return 1;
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
          "Generated by `hf-bench mobility` (libhydrofiber %s, OPENBLAS_NUM_THREADS=%s). Do not edit;\n"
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
  if (rc == 0)
    ex_gnuplot(PROG, outdir, "accuracy-mobility.gp",
               "set terminal pngcairo size 900,600 noenhanced\nset output 'accuracy-mobility.png'\n"
               "set logscale xy\nset grid\nset xlabel 'time per evaluation (s)'\nset ylabel 'relative error'\n"
               "set key outside\nset title 'Mobility models: error against run time'\n"
               "plot 'accuracy-mobility.dat' u 3:($2>0?$2:1e-16):1 w labels point pt 7 offset 1,0 t 'S1', "
               "'' u 5:($4>0?$4:1e-16) w p pt 5 t 'S3', '' u 7:($6>0?$6:1e-16) w p pt 9 t 'chain of 6'\n");
  fprintf(stderr, PROG ": wrote %s\n", path);
  return rc;
}

