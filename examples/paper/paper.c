/* hf-paper: reproduce the paper's numerical section (docs/model.md §7) with the
 * library's own runs: short- and long-time runs of S1-S4, figures (gnuplot), the
 * side-by-side table reproduction.md, convergence checks, and the
 * error-against-run-time study of the mobility models. An example program:
 * libhydrofiber's public API only, with the helpers of examples/common. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <hydrofiber.h>

#include "example.h"

#define PROG "hf-paper"

/* --keep: runs whose folder already holds a finished run are not made again
 * (set once by main, before any run). */
static int keep_runs = 0;

static ex_run kept(const char *dir) {
  const ex_run r = {HF_OK, NAN, ex_run_wall(dir), 0};
  fprintf(stderr, PROG ": kept the run in %s\n", dir);
  return r;
}

static ex_run run_scene(int s, const char *const *kv, const char *dir) {
  if (keep_runs && ex_run_done(dir)) return kept(dir);
  return ex_run_scene(PROG, ex_scene_text(s), ex_scene_names[s], kv, dir);
}

static ex_run run_scene_budget(int s, const char *const *kv, const char *dir, unsigned budget) {
  if (keep_runs && ex_run_done(dir)) return kept(dir);
  return ex_run_scene_budget(PROG, ex_scene_text(s), ex_scene_names[s], kv, dir, budget);
}

/* "stepper at rtol R, atol A": the stepper settings of the scene files. */
static void scene_stepper_text(char *buf, size_t len) {
  hf_scene *sc = NULL;
  char st[32] = "?", rt[32] = "?", at_[32] = "?";
  if (hf_scene_create(&sc) == HF_OK && hf_scene_parse_string(sc, ex_scene_text(0), "S1") == HF_OK) {
    hf_scene_get(sc, "stepper", st, sizeof st);
    hf_scene_get(sc, "rtol", rt, sizeof rt);
    hf_scene_get(sc, "atol", at_, sizeof at_);
  }
  hf_scene_destroy(&sc);
  snprintf(buf, len, "%s at rtol %g, atol %g", st, strtod(rt, NULL), strtod(at_, NULL));
}
static const char *plot_head =
    "set datafile separator ','\nset datafile missing 'nan'\nset grid\nset key autotitle columnhead\n"
    "set terminal pngcairo size 1400,450 noenhanced font ',11'\n";

/* The figures of the runs DIR holds: short time and snapshots when all four
 * short runs are there, long time when the long runs are. */
static void paper_figures(const char *out, const double fall[4], int have_short, int have_long) {
  if (!have_short && !have_long) return;
  char s[16384];
  int n = snprintf(s, sizeof s, "%s", plot_head);
  /* short time (x range: to the fall of 250 d) */
  if (have_short)
    n += snprintf(s + n, sizeof s - n,
                  "set output 'short_thetat.png'\nset multiplot layout 1,2\nset xlabel 't / tau'\nset ylabel 'theta~ / deg'\n"
                  "set title 'S1'\nplot [0:%g] 'short/S1/observables.csv' u 't':'thetat1' w l t 'fiber 1', '' u 't':'thetat2' w l dt 2 t 'fiber 2'\n"
                  "set title 'S2'\nplot [0:%g] 'short/S2/observables.csv' u 't':'thetat1' w l t 'fiber 1', '' u 't':'thetat2' w l dt 2 t 'fiber 2'\n"
                  "unset multiplot\nset title ''\n"
                  "set output 'short_dH_dZ.png'\nset multiplot layout 1,2\n"
                  "set ylabel 'Delta H / d'\nplot 'short/S1/observables.csv' u 't':'dH' w l t 'S1', 'short/S2/observables.csv' u 't':'dH' w l t 'S2', 'short/S3/observables.csv' u 't':'dH' w l t 'S3', 'short/S4/observables.csv' u 't':'dH' w l t 'S4'\n"
                  "set ylabel 'Delta Z / d'\nplot 'short/S1/observables.csv' u 't':'dZ' w l t 'S1', 'short/S2/observables.csv' u 't':'dZ' w l t 'S2', 'short/S3/observables.csv' u 't':'dZ' w l t 'S3', 'short/S4/observables.csv' u 't':'dZ' w l t 'S4'\n"
                  "unset multiplot\n",
                  isfinite(fall[0]) ? fall[0] : 1700.0, isfinite(fall[1]) ? fall[1] : 1700.0);
  /* snapshots every 68 tau over the first 250 d: front (xz) and side (yz) views */
  for (int k = 0; have_short && k < 4; k++)
    n += snprintf(s + n, sizeof s - n,
                  "set datafile separator whitespace\n"
                  "set terminal pngcairo size 900,1100 noenhanced font ',11'\nset output 'snapshots_%s.png'\n"
                  "set multiplot layout 1,2 title '%s: every 68 tau over the first 250 d (the two fibers in two colours)'\n"
                  "unset key\n"
                  "set xlabel 'x / d'\nset ylabel 'z / d'\nset title 'front (xz)'\n"
                  "plot 'short/%s/snapshots.dat' u 2:4:(column(1)) w lp lc var pt 7 ps 0.4 dt 1\n"
                  "set xlabel 'y / d'\nset title 'side (yz)'\n"
                  "plot 'short/%s/snapshots.dat' u 3:4:(column(1)) w lp lc var pt 7 ps 0.4\n"
                  "unset multiplot\nset key\nset title ''\nset datafile separator ','\n"
                  "set terminal pngcairo size 1400,450 noenhanced font ',11'\n",
                  ex_scene_names[k], ex_scene_names[k], ex_scene_names[k], ex_scene_names[k]);
  if (have_long)
    n += snprintf(s + n, sizeof s - n,
                  "set output 'long_dtheta_dH_dZ.png'\nset multiplot layout 1,3\nset xlabel 't / tau'\n"
                  "set ylabel 'Delta theta / deg'\nplot for [c in 'S1 S2 S3 S4 S3_repulsion'] 'long/'.c.'/observables.csv' u 't':'dtheta' w l t c\n"
                  "set ylabel 'Delta H / d'\nplot for [c in 'S1 S2 S3 S4 S3_repulsion'] 'long/'.c.'/observables.csv' u 't':'dH' w l t c\n"
                  "set ylabel 'Delta Z / d'\nplot for [c in 'S1 S2 S3 S4 S3_repulsion'] 'long/'.c.'/observables.csv' u 't':'dZ' w l t c\n"
                  "unset multiplot\n"
                  "set terminal pngcairo size 1400,450 noenhanced font ',11'\nset output 'long_terminal.png'\n"
                  "set datafile separator whitespace\n"
                  "set multiplot layout 1,4 title 'terminal configurations, top view (xy), the two fibers in two colours (S3: with repulsion)'\n"
                  "set size ratio -1\nunset key\nset xlabel 'x - x_c / d'\nset ylabel 'y - y_c / d'\n"
                  "do for [c in 'S1 S2 S3_repulsion S4'] {\n set title c\n plot 'long/'.c.'/terminal.dat' u 2:3:(column(1)) w lp lc var pt 7 ps 1.5\n}\n"
                  "unset multiplot\n");
  ex_gnuplot(PROG, out, "figures.gp", s);
}

/* snapshots.dat from trajectory.xyz: fiber x y z per bead, blank line between fibers,
 * frames at multiples of every (in tau) up to tmax; coordinates in d (radius 0.5). */
static void write_snapshots(const char *dir, double every, double tmax) {
  char in[4200], out[4200];
  snprintf(in, sizeof in, "%s/trajectory.xyz", dir);
  snprintf(out, sizeof out, "%s/snapshots.dat", dir);
  FILE *f = fopen(in, "r"), *g = fopen(out, "w");
  if (!f || !g) {
    if (f) fclose(f);
    if (g) fclose(g);
    return;
  }
  char line[512];
  while (fgets(line, sizeof line, f)) {
    const size_t n = strtoul(line, NULL, 10);
    if (!fgets(line, sizeof line, f)) break;
    const double t = strtod(strstr(line, "Time=") ? strstr(line, "Time=") + 5 : line, NULL);
    const double q = t / every;
    const int take = fabs(q - nearbyint(q)) < 1e-9 && t <= tmax;
    int last_fiber = -1;
    for (size_t b = 0; b < n; b++) {
      if (!fgets(line, sizeof line, f)) break;
      double x, y, z;
      int fib;
      if (take && sscanf(line, "B %lf %lf %lf %d", &x, &y, &z, &fib) == 4) {
        if (last_fiber >= 0 && fib != last_fiber) fprintf(g, "\n");
        fprintf(g, "%d %.6g %.6g %.6g\n", fib, x, y, z);
        last_fiber = fib;
      }
    }
    if (take) fprintf(g, "\n");
  }
  fclose(f);
  fclose(g);
}

/* terminal.dat from final.scene: fiber x y z relative to the pair centre. */
static void write_terminal(const char *dir) {
  char in[4200], out[4200];
  snprintf(in, sizeof in, "%s/final.scene", dir);
  snprintf(out, sizeof out, "%s/terminal.dat", dir);
  FILE *f = fopen(in, "r"), *g = fopen(out, "w");
  if (!f || !g) {
    if (f) fclose(f);
    if (g) fclose(g);
    return;
  }
  double p[64][3];
  int fib[64], n = 0, cur = 0;
  char line[512];
  while (fgets(line, sizeof line, f) && n < 64) {
    if (strncmp(line, "beads", 5) == 0) {
      cur++;
      continue;
    }
    if (cur > 0 && sscanf(line, "%lf %lf %lf", &p[n][0], &p[n][1], &p[n][2]) == 3) fib[n++] = cur;
  }
  double c[3] = {0, 0, 0};
  for (int i = 0; i < n; i++)
    for (int a = 0; a < 3; a++) c[a] += p[i][a] / n;
  for (int i = 0; i < n; i++) {
    if (i > 0 && fib[i] != fib[i - 1]) fprintf(g, "\n");
    fprintf(g, "%d %.6g %.6g %.6g\n", fib[i], p[i][0] - c[0], p[i][1] - c[1], p[i][2] - c[2]);
  }
  fclose(f);
  fclose(g);
}

/* The paper's values, read from its text (about / near). */
static const double paper_fall[4] = {1400, 1350, 1550, 1550};   /* fall of 250 d (tau) */
static const double paper_dh[2] = {20, 22};                     /* S3, S4: max Delta H (d) */
#define PAPER_S4_DZ 12.0                                        /* S4: max |Delta Z| (d) */
#define PAPER_PEAK_T 1000.0                                     /* S3, S4: time of those maxima */
static const double paper_contact[4] = {20000, 13000, 9100, 11700}; /* contact times (tau) */

/* Thresholds of the discussion's sentences. */
#define AGREE_REL 0.10         /* "agree with the paper": the table notes differences above it */
#define CONVERGED_REL 1e-2     /* short-time numbers converged at the per-cent level */
#define CONTACT_CONVERGED 1e-3 /* a contact time converged in the tolerance */
#define ALIGNED_RESIDUAL 1e-3  /* a pair "arrives aligned" */
#define EXCURSION_FRACTION 0.5 /* S2's excursion "is there" above half the paper's */

static void row(FILE *md, const char *what, const char *paper, double ours, const char *unit, double paper_v,
                const char *note) {
  char o[64], d[64];
  if (isfinite(ours)) /* four digits, but whole numbers from 1e4 on (17908, not 1.791e+04) */
    snprintf(o, sizeof o, fabs(ours) >= 1e4 ? "%.0f %s" : "%.4g %s", ours, unit);
  else
    snprintf(o, sizeof o, "not reached");
  if (isfinite(ours) && isfinite(paper_v))
    snprintf(d, sizeof d, "%+.1f %%", 100.0 * (ours - paper_v) / fabs(paper_v));
  else
    snprintf(d, sizeof d, "-");
  const int big = isfinite(ours) && isfinite(paper_v) && fabs(ours - paper_v) > AGREE_REL * fabs(paper_v);
  fprintf(md, "| %s | %s | %s | %s | %s |\n", what, paper, o, d, big || !isfinite(ours) ? note : "");
}

/* S2 as printed vs other readings of its initial condition (sign and angle
 * conventions): which reading shows the paper's vertical excursion? */
typedef struct s2_reading { const char *label, *f1, *f2; } s2_reading;
static const s2_reading s2_readings[] = {
    {"as printed (phi2 = -45)", "fiber 4 0 0 0 105 0", "fiber 4 0.6 3.3 0.05 119 -45"},
    {"phi2 = +45 (sign of phi)", "fiber 4 0 0 0 105 0", "fiber 4 0.6 3.3 0.05 119 45"},
    {"x and y of the offset swapped", "fiber 4 0 0 0 105 0", "fiber 4 3.3 0.6 0.05 119 -45"},
    {"offset negated (fiber 1 minus fiber 2)", "fiber 4 0 0 0 105 0", "fiber 4 -0.6 -3.3 -0.05 119 -45"},
    {"theta2 = 180 - 119", "fiber 4 0 0 0 105 0", "fiber 4 0.6 3.3 0.05 61 -45"},
};
#define NS2 ((int)(sizeof s2_readings / sizeof s2_readings[0]))

/* The paper's description of S2's excursion: |Delta Z| up to about 3 d near
 * t ~ 600 tau, back to about 0 at ~1100 tau. A maximum counts as "returned"
 * when |dZ(1100)| is below a quarter of it. */
#define S2_PAPER_MAX 3.0
#define S2_PAPER_T 600.0
#define S2_PAPER_T_BACK 1100.0
#define S2_RETURN_FRACTION 0.25

/* One reading's run, read back from its folder. */
typedef struct s2_result {
  int ok;
  double max, t_at, z600, z_back, fall;
} s2_result;

static s2_result s2_read(const char *out, int v) {
  s2_result r = {0, NAN, NAN, NAN, NAN, NAN};
  char path[4200];
  snprintf(path, sizeof path, "%s/s2_readings/%d/observables.csv", out, v);
  ex_csv c;
  if (ex_csv_read(&c, path) != 0) return r;
  r.fall = ex_fall_time(&c, 250.0);
  r.max = ex_col_max(&c, "dZ", 1, isfinite(r.fall) ? r.fall : INFINITY, &r.t_at);
  r.z600 = ex_csv_interp(&c, "dZ", S2_PAPER_T);
  r.z_back = ex_csv_interp(&c, "dZ", S2_PAPER_T_BACK);
  r.ok = c.nrow > 0 && isfinite(r.max);
  ex_csv_free(&c);
  return r;
}

/* The distance of a reading from the paper's description (0: exactly it). */
static double s2_score(const s2_result *r) {
  return fabs(r->t_at - S2_PAPER_T) / S2_PAPER_T + fabs(r->z_back) / fmax(r->max, 1e-9) +
         fabs(r->max - S2_PAPER_MAX) / S2_PAPER_MAX;
}

/* The reading closest to the paper's description; -1 if none ran. */
static int s2_best(const char *out, s2_result *best) {
  int b = -1;
  double score = INFINITY;
  for (int v = 0; v < NS2; v++) {
    const s2_result r = s2_read(out, v);
    if (r.ok && s2_score(&r) < score) {
      score = s2_score(&r);
      b = v;
      *best = r;
    }
  }
  return b;
}

/* "peaks early at 1.10 d (t = 164 tau) and does not return (dZ(1100) = ...)":
 * one reading's maximum, said against the paper's description. */
static void s2_describe(char *buf, size_t len, const s2_result *r) {
  const char *when = r->t_at < 0.67 * S2_PAPER_T ? "early, " : r->t_at > 1.5 * S2_PAPER_T ? "late, " : "";
  const int back = fabs(r->z_back) < S2_RETURN_FRACTION * r->max;
  snprintf(buf, len, "peaks %sat %.2f d (t = %.0f tau), and %s (dZ(%.0f) = %.2f d)", when, r->max, r->t_at,
           back ? "comes back" : "does not come back", S2_PAPER_T_BACK, r->z_back);
}

static void s2_runs(const char *out) {
  /* the scene's material and settings without its fibers */
  char base[4096];
  size_t n = 0;
  for (const char *p = ex_scene_text(1); *p && n < sizeof base - 1;) {
    const char *e = strchr(p, '\n');
    const size_t l = e ? (size_t)(e - p + 1) : strlen(p);
    if (strncmp(p, "fiber", 5) != 0 && n + l < sizeof base - 1) {
      memcpy(base + n, p, l);
      n += l;
    }
    p += l;
  }
  base[n] = '\0';
  for (int v = 0; v < NS2; v++) {
    char text[4600], dir[4096];
    snprintf(text, sizeof text, "%s%s\n%s\n", base, s2_readings[v].f1, s2_readings[v].f2);
    snprintf(dir, sizeof dir, "%s/s2_readings/%d", out, v);
    (void)ex_mkdirs(dir); /* the output folder was checked up front */
    const char *kv[] = {"t_end", "1700", "dt_out", "4", NULL};
    ex_run_scene(PROG, text, "S2 reading", kv, dir);
    fprintf(stderr, PROG ": S2 reading %d done\n", v);
  }
}

/* s2_readings.md from the runs DIR/s2_readings holds (nothing when none). */
static void s2_page(const char *out) {
  s2_result res[NS2];
  int any = 0;
  for (int v = 0; v < NS2; v++) any |= (res[v] = s2_read(out, v)).ok;
  if (!any) return;
  char mdpath[4200];
  snprintf(mdpath, sizeof mdpath, "%s/s2_readings.md", out);
  FILE *md = fopen(mdpath, "w");
  if (md == NULL) return;
  fprintf(md, "# S2: the printed initial condition and other readings of it\n\n"
              "Generated by `hf-paper --parts s2`.\n\n"
              "The paper says |Delta Z| of S2 rises to about 3 d at t ~ 600 tau and returns to about 0 at\n"
              "~1100 tau. Short runs (multipole L = 3 with lubrication) of the printed condition and of\n"
              "readings with another sign or angle convention:\n\n"
              "| reading | max abs(dZ) (d) | at t (tau) | dZ(600) | dZ(1100) | fall 250 d (tau) |\n|---|---|---|---|---|---|\n");
  for (int v = 0; v < NS2; v++)
    if (res[v].ok)
      fprintf(md, "| %s | %.2f | %.0f | %.2f | %.2f | %.0f |\n", s2_readings[v].label, res[v].max, res[v].t_at,
              res[v].z600, res[v].z_back, res[v].fall);
  s2_result b = {0, NAN, NAN, NAN, NAN, NAN};
  const int best = s2_best(out, &b);
  char printed[256] = "did not run";
  if (res[0].ok) s2_describe(printed, sizeof printed, &res[0]);
  fprintf(md,
          "\nThe reading closest to the paper's description (maximum near 600 tau, back to ~0 at 1100 tau, about\n"
          "3 d) is **%s**: max |dZ| = %.2f d at t = %.0f tau, dZ(1100) = %.2f d. The printed condition\n"
          "(first row) %s.",
          s2_readings[best].label, b.max, b.t_at, b.z_back, printed);
  if (best != 0)
    fprintf(md, " We keep the printed values as the scene S2 and report this as evidence that\n"
                "the printed table may carry a different convention.\n");
  else
    fprintf(md, " The printed values are the closest reading: no other convention is suggested.\n");
  fclose(md);
}

/* The multipole orders of S1's long convergence runs (the second is the paper's
 * L = 3); L = 8 costs ~6 min on one core. */
static const int long_orders[] = {2, 3, 4, 5, 6, 8};
#define NLONG_ORDERS ((int)(sizeof long_orders / sizeof long_orders[0]))

/* The contact repulsion of issue 6 case 12 (not the paper's model), as scene keys. */
#define REPULSION_KV "repulsion_force", "1", "repulsion_range", "0.0005"

/* One row of a long-time convergence table: scene s run to contact with the
 * scene keys `extra` (NULL-terminated pairs) set, in DIR/convergence/<name>;
 * the row's first cells are `cells` ("ros34pw2 | 1e-6"). */
static void contact_row(FILE *md, const char *out, int s, const char *name, const char *cells,
                        const char *const *extra, unsigned budget) {
  char dir[4096], path[4200], status[32];
  snprintf(dir, sizeof dir, "%s/convergence/%s", out, name);
  if (md == NULL) { /* run it */
    (void)ex_mkdirs(dir);
    const char *kv[24] = {"t_end", "40000", "dt_out", "10", "stop_dend", "1.005"};
    size_t n = 6;
    for (size_t i = 0; extra[i] && n + 2 < sizeof kv / sizeof kv[0]; i += 2) {
      kv[n++] = extra[i];
      kv[n++] = extra[i + 1];
    }
    kv[n] = NULL;
    const ex_run r = run_scene_budget(s, kv, dir, budget);
    fprintf(stderr, PROG ": convergence %s: %s, %.1f s\n", name, r.status == -2 ? "wall-time budget exhausted" : "done",
            r.wall);
    return;
  }
  /* the row, from the folder: the last time of a run that ended without error */
  ex_csv c;
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  ex_run_key(dir, "status", status, sizeof status);
  double tc = NAN;
  if (strcmp(status, "0") == 0 && ex_csv_read(&c, path) == 0) {
    tc = ex_csv_last(&c, "t");
    ex_csv_free(&c);
  }
  fprintf(md, "| %s | %.3f | %.1f |\n", cells, tc, ex_run_wall(dir));
}

/* A stepper setting of a tolerance table (atol NULL: the scene files'). */
typedef struct tol_row {
  const char *stepper, *rtol, *atol;
} tol_row;

/* The rows of a long-time tolerance table: scene s to contact with each
 * setting (and the contact repulsion when `repulsion`), in
 * DIR/convergence/<prefix>_long_<stepper>_rtol<rtol>. */
static void tolerance_rows(FILE *md, const char *out, int s, const char *prefix, const tol_row *rows, size_t n,
                           int repulsion, unsigned budget) {
  for (size_t k = 0; k < n; k++) {
    char name[64], cells[64];
    snprintf(name, sizeof name, "%s_long_%s_rtol%s", prefix, rows[k].stepper, rows[k].rtol);
    snprintf(cells, sizeof cells, "%s | %s", rows[k].stepper, rows[k].rtol);
    const char *extra[12] = {"stepper", rows[k].stepper, "rtol", rows[k].rtol};
    size_t e = 4;
    if (rows[k].atol) {
      extra[e++] = "atol";
      extra[e++] = rows[k].atol;
    }
    if (repulsion) {
      const char *rep[4] = {REPULSION_KV};
      for (int i = 0; i < 4; i++) extra[e++] = rep[i];
    }
    extra[e] = NULL;
    contact_row(md, out, s, name, cells, extra, budget);
  }
}

/* The contact time of a convergence row's run (NAN when it did not reach the
 * stop distance or did not run). */
static double contact_time(const char *out, const char *subdir) {
  char path[4200];
  ex_csv c;
  double t = NAN;
  snprintf(path, sizeof path, "%s/convergence/%s/observables.csv", out, subdir);
  if (ex_csv_read(&c, path) == 0) {
    if (c.nrow && fabs(ex_csv_at(&c, c.nrow - 1, "dend") - 1.005) < 1e-6) t = ex_csv_at(&c, c.nrow - 1, "t");
    ex_csv_free(&c);
  }
  return t;
}

/* The short-time number of scene s that the convergence table follows (S1:
 * fall of 250 d; S2: max |dZ|; S3: max dH; S4: max |dZ|, over the fall), from
 * the run in dir; NAN when it is not there. */
static double short_quantity(const char *dir, int s) {
  char path[4200];
  snprintf(path, sizeof path, "%s/observables.csv", dir);
  ex_csv c;
  if (ex_csv_read(&c, path) != 0) return NAN;
  const double fall = ex_fall_time(&c, 250.0);
  double t_at, v = fall;
  if (s == 1 || s == 3) v = ex_col_max(&c, "dZ", 1, fall, &t_at);
  if (s == 2) v = ex_col_max(&c, "dH", 0, fall, &t_at);
  ex_csv_free(&c);
  return v;
}

/* The largest relative difference of the four short-time numbers between two
 * variants of the convergence table (folder tags); NAN unless all ran. */
static double short_spread(const char *out, const char *tag_a, const char *tag_b) {
  double worst = 0.0;
  for (int s = 0; s < EX_NSCENES; s++) {
    char a[4096], b[4096];
    snprintf(a, sizeof a, "%s/convergence/%s_%s", out, ex_scene_names[s], tag_a);
    snprintf(b, sizeof b, "%s/convergence/%s_%s", out, ex_scene_names[s], tag_b);
    const double qa = short_quantity(a, s), qb = short_quantity(b, s);
    if (!isfinite(qa) || !isfinite(qb)) return NAN;
    worst = fmax(worst, fabs(qa - qb) / fabs(qb));
  }
  return worst;
}

/* Our own convergence: the short-time statements in L, in the tolerance of the
 * adaptive steppers and in the step size of fixed-step RK4; the contact time of
 * S1 in L and in the tolerance. Every variant sets up to two scene keys over
 * the scene files' settings. */
enum { CONV_SHORT = 1, CONV_ORDER = 2, CONV_S1_TOL = 4, CONV_S3REP_TOL = 8 };

/* Runs the convergence parts in `run` (CONV_* bits; md NULL), or writes the
 * page from the runs DIR/convergence holds (run 0, md the page). */
static void convergence_pass(FILE *md, const char *out, unsigned budget, unsigned run) {
  if (md) fprintf(md, "# Convergence of our numbers\n\nGenerated by `hf-paper --parts convergence`. Every run "
              "uses the scene files' settings (examples/scenes: multipole L = 3 with lubrication, the stepper and "
              "tolerance of the row \"scene default\") except what its row names.\n\n"
              "Short time, in the multipole order L, in the stepper's tolerance and in a fixed step size "
              "(classical RK4):\n\n"
              "| run | S1 fall 250 d (tau) | S2 max abs(dZ) (d) | S3 max dH (d) | S4 max abs(dZ) (d) | wall time, 4 scenes (s) |\n"
              "|---|---|---|---|---|---|\n");
  typedef struct variant { const char *label, *kv[5]; } variant;
  const variant variants[] = {
      {"scene default", {NULL}},
      {"L = 2", {"order", "2", NULL}},
      {"L = 4", {"order", "4", NULL}},
      {"ros34pw2 rtol 1e-5", {"stepper", "ros34pw2", "rtol", "1e-5", NULL}},
      {"ros34pw2 rtol 1e-7", {"stepper", "ros34pw2", "rtol", "1e-7", NULL}},
      {"dopri5 rtol 1e-7", {"stepper", "dopri5", "rtol", "1e-7", NULL}},
      {"dopri5 rtol 1e-9", {"stepper", "dopri5", "rtol", "1e-9", NULL}},
      {"rk4 dt 2", {"stepper", "rk4", "dt", "2", NULL}},
      {"rk4 dt 1", {"stepper", "rk4", "dt", "1", NULL}},
      {"rk4 dt 0.5", {"stepper", "rk4", "dt", "0.5", NULL}}};
  for (size_t v = 0; v < sizeof variants / sizeof variants[0] && (md || (run & CONV_SHORT)); v++) {
    double val[4] = {NAN, NAN, NAN, NAN}, secs = 0.0;
    char tag[64] = "default";
    if (variants[v].kv[0]) snprintf(tag, sizeof tag, "%s%s%s%s", variants[v].kv[0], variants[v].kv[1],
                                    variants[v].kv[2] ? variants[v].kv[2] : "",
                                    variants[v].kv[2] ? variants[v].kv[3] : "");
    for (int s = 0; s < 4; s++) {
      char dir[4096];
      snprintf(dir, sizeof dir, "%s/convergence/%s_%s", out, ex_scene_names[s], tag);
      if (md == NULL) {
        (void)ex_mkdirs(dir);
        const char *kv[10] = {"t_end", "1700", "dt_out", "4"};
        for (int i = 0; i < 4 && variants[v].kv[i]; i++) kv[4 + i] = variants[v].kv[i];
        run_scene(s, kv, dir);
        continue;
      }
      char status[32];
      ex_run_key(dir, "status", status, sizeof status);
      secs += ex_run_wall(dir);
      if (strcmp(status, "0") == 0) val[s] = short_quantity(dir, s);
    }
    if (md)
      fprintf(md, "| %s | %.3f | %.5f | %.5f | %.5f | %.1f |\n", variants[v].label, val[0], val[1], val[2], val[3],
              secs);
    else
      fprintf(stderr, PROG ": convergence %s done\n", variants[v].label);
  }
  if (md) fprintf(md, "\nThe fall time is read from the output rows every 4 tau (linear interpolation), so it is resolved to "
              "about 1e-2 tau; the maxima are over the same rows.\n");
  if (md) fprintf(md, "\nLong time, S1's contact time in the multipole order (scene's stepper and tolerance):\n\n"
                  "| L | contact time (tau) | wall time (s) |\n|---|---|---|\n");
  for (int k = 0; k < NLONG_ORDERS && (md || (run & CONV_ORDER)); k++) {
    char name[64], order[8];
    snprintf(order, sizeof order, "%d", long_orders[k]);
    snprintf(name, sizeof name, "S1_long_L%s", order);
    const char *extra[] = {"order", order, NULL};
    contact_row(md, out, 0, name, order, extra, budget);
  }
  if (md) fprintf(md, "\nLong time, S1's contact time in the tolerance (L = 3; rtol as given, atol as in the scene files):\n\n"
                  "| stepper | rtol | contact time (tau) | wall time (s) |\n|---|---|---|---|\n");
  const tol_row s1_rows[] = {{"ros34pw2", "1e-5", NULL}, {"ros34pw2", "1e-6", NULL}, {"ros34pw2", "1e-7", NULL},
                             {"dopri5", "1e-7", NULL},   {"dopri5", "1e-8", NULL}};
  if (md || (run & CONV_S1_TOL)) tolerance_rows(md, out, 0, "S1", s1_rows, sizeof s1_rows / sizeof s1_rows[0], 0, budget);
  /* S3 with the repulsion: its run passes the episode of one fiber standing on
   * the other, after which differences grow; it needs a tighter tolerance */
  if (md) fprintf(md, "\nLong time, S3 with the contact repulsion (repulsion_force = 1, repulsion_range = 0.0005; not the "
              "paper's model): contact time in the tolerance (L = 3, atol = 1e-2 rtol):\n\n"
              "| stepper | rtol | contact time (tau) | wall time (s) |\n|---|---|---|---|\n");
  const tol_row rep_rows[] = {{"ros34pw2", "1e-6", "1e-8"},
                              {"ros34pw2", "1e-7", "1e-9"},
                              {"ros34pw2", "1e-8", "1e-10"},
                              {"dopri5", "1e-8", "1e-10"}};
  if (md || (run & CONV_S3REP_TOL))
    tolerance_rows(md, out, 2, "S3rep", rep_rows, sizeof rep_rows / sizeof rep_rows[0], 1, budget);
}

/* The convergence parts in `run` (CONV_* bits), then convergence.md from the
 * runs DIR/convergence holds (none: no page). */
static void convergence(const char *out, unsigned budget, unsigned run) {
  if (run) convergence_pass(NULL, out, budget, run);
  char path[4200];
  struct stat st;
  snprintf(path, sizeof path, "%s/convergence", out);
  if (stat(path, &st) != 0) return;
  snprintf(path, sizeof path, "%s/convergence.md", out);
  FILE *md = fopen(path, "w");
  if (md == NULL) return;
  convergence_pass(md, out, budget, 0);
  fclose(md);
}

/* Error against run time of the mobility models (the paper's question: how much
 * precision buys): S2 and S3 to t = 1000 tau, reference L = 6 with lubrication. */
static void precision(const char *out) {
  typedef struct pm { const char *label, *mob, *order, *lub; } pm;
  const pm models[] = {{"free", "free", "3", "off"},       {"rp", "rp", "3", "off"},
                       {"L=1", "multipole", "1", "off"},   {"L=2", "multipole", "2", "off"},
                       {"L=3", "multipole", "3", "off"},   {"L=4", "multipole", "4", "off"},
                       {"L=1 lub", "multipole", "1", "on"}, {"L=2 lub", "multipole", "2", "on"},
                       {"L=3 lub", "multipole", "3", "on"}, {"L=4 lub", "multipole", "4", "on"},
                       {"L=6 lub (reference)", "multipole", "6", "on"}};
  const int nm = (int)(sizeof models / sizeof models[0]);
  const int sc[2] = {1, 2};
  double q[2][16][4], tw[2][16];
  for (int a = 0; a < 2; a++)
    for (int m = 0; m < nm; m++) {
      char dir[4096], path[4200];
      snprintf(dir, sizeof dir, "%s/precision/%s_%d", out, ex_scene_names[sc[a]], m);
      (void)ex_mkdirs(dir);
      const char *kv[] = {"t_end", "1000", "dt_out", "10", "mobility", models[m].mob, "order", models[m].order,
                          "lubrication", models[m].lub, NULL};
      ex_run r = run_scene(sc[a], kv, dir);
      tw[a][m] = r.wall;
      ex_csv c;
      snprintf(path, sizeof path, "%s/observables.csv", dir);
      for (int k = 0; k < 4; k++) q[a][m][k] = NAN;
      if (r.status == HF_OK && ex_csv_read(&c, path) == 0) {
        q[a][m][0] = ex_csv_interp(&c, "dH", 1000.0);
        q[a][m][1] = ex_csv_interp(&c, "dZ", 1000.0);
        q[a][m][2] = ex_csv_interp(&c, "theta1", 1000.0);
        q[a][m][3] = ex_csv_interp(&c, "theta2", 1000.0);
        ex_csv_free(&c);
      }
      fprintf(stderr, PROG ": precision %s %s: %.1f s\n", ex_scene_names[sc[a]], models[m].label, r.wall);
    }
  char path[4200];
  snprintf(path, sizeof path, "%s/precision.md", out);
  FILE *md = fopen(path, "w");
  snprintf(path, sizeof path, "%s/precision.dat", out);
  FILE *dat = fopen(path, "w");
  if (!md || !dat) {
    if (md) fclose(md);
    if (dat) fclose(dat);
    return;
  }
  fprintf(md,
          "# How much precision buys: error against run time (S2, S3, t = 1000 tau)\n\n"
          "Generated by `hf-paper --parts precision` (libhydrofiber %s). Each run integrates the\n"
          "scene to t = 1000 tau (the scene files' stepper settings) with one mobility model; the reference is multipole\n"
          "L = 6 with lubrication. Error: the largest of |dH - ref|/ref dH, |dZ - ref|/max(|ref dZ|, 1 d),\n"
          "|theta_i - ref|/ref theta_i at t = 1000 tau. Wall time of the whole run on one core\n"
          "(OPENBLAS_NUM_THREADS=1, shared machine).\n\n"
          "| model | S2 dH (d) | S2 dZ (d) | S2 theta1, theta2 (deg) | S2 error | S2 wall (s) | S3 dH (d) | S3 dZ (d) | S3 theta1, theta2 (deg) | S3 error | S3 wall (s) |\n"
          "|---|---|---|---|---|---|---|---|---|---|---|\n",
          hf_version_string());
  fprintf(dat, "# model err_S2 wall_S2 err_S3 wall_S3\n");
  const int ref = nm - 1;
  int best = -1;
  for (int m = 0; m < nm; m++) {
    double err[2];
    for (int a = 0; a < 2; a++) {
      const double *r = q[a][ref], *v = q[a][m];
      err[a] = fmax(fmax(fabs(v[0] - r[0]) / fabs(r[0]), fabs(v[1] - r[1]) / fmax(fabs(r[1]), 1.0)),
                    fmax(fabs(v[2] - r[2]) / fabs(r[2]), fabs(v[3] - r[3]) / fabs(r[3])));
    }
    fprintf(md, "| %s | %.4f | %.4f | %.3f, %.3f | %.2e | %.3g | %.4f | %.4f | %.3f, %.3f | %.2e | %.3g |\n",
            models[m].label, q[0][m][0], q[0][m][1], q[0][m][2], q[0][m][3], err[0], tw[0][m], q[1][m][0],
            q[1][m][1], q[1][m][2], q[1][m][3], err[1], tw[1][m]);
    if (m != ref) {
      fprintf(dat, "\"%s\" %.6e %.6e %.6e %.6e\n", models[m].label, fmax(err[0], 1e-16), tw[0][m], fmax(err[1], 1e-16), tw[1][m]);
      if (err[0] <= 0.01 && err[1] <= 0.01 && (best < 0 || tw[0][m] + tw[1][m] < tw[0][best] + tw[1][best])) best = m;
    }
  }
  if (best >= 0)
    fprintf(md, "\nCheapest model within 1%% of the reference for both scenes: **%s**.\n", models[best].label);
  else
    fprintf(md, "\nNo model below L = 6 stays within 1%% of the reference for both scenes.\n");
  fprintf(md, "\nPlot: precision.png (error against wall time, log-log).\n");
  fclose(md);
  fclose(dat);
  char s[2048];
  snprintf(s, sizeof s,
           "set terminal pngcairo size 900,600 noenhanced\nset output 'precision.png'\nset logscale xy\nset grid\n"
           "set xlabel 'wall time of the run (s)'\nset ylabel 'relative error at t = 1000 tau'\nset key outside\n"
           "plot 'precision.dat' u 3:2:1 w labels point pt 7 offset 1,0 t 'S2', '' u 5:4 w p pt 5 t 'S3'\n");
  ex_gnuplot(PROG, out, "precision.gp", s);
}

/* "a, b and c" from n items. */
static void join(char *buf, size_t len, int n, const char *const *items) {
  buf[0] = '\0';
  for (int k = 0; k < n; k++)
    snprintf(buf + strlen(buf), len - strlen(buf), "%s%s", k == 0 ? "" : k == n - 1 ? " and " : ", ", items[k]);
}

/* Short time: fall times, maxima and their times against the paper's text. */
static void discuss_short(FILE *md, const char *out, const ex_csv sh[4], const double fall[4]) {
  double worst = 0.0;
  int n = 0;
  for (int s = 0; s < 4; s++)
    if (isfinite(fall[s])) worst = fmax(worst, fabs(fall[s] - paper_fall[s]) / paper_fall[s]), n++;
  double t_at[3] = {NAN, NAN, NAN}, span[3] = {NAN, NAN, NAN};
  const char *what[3] = {"S3's Delta H", "S4's Delta H", "S4's abs(Delta Z)"};
  for (int q = 0; q < 3; q++) {
    const ex_csv *c = &sh[q == 0 ? 2 : 3];
    const int s = q == 0 ? 2 : 3;
    if (c->nrow == 0) continue;
    const char *col = q == 2 ? "dZ" : "dH";
    const int absval = q == 2;
    const double m = ex_col_max(c, col, absval, fall[s], &t_at[q]), paper_m = q == 2 ? PAPER_S4_DZ : paper_dh[s - 2];
    worst = fmax(worst, fabs(m - paper_m) / paper_m);
    double lo, hi;
    ex_peak_span(c, col, absval, fall[s], m, t_at[q], 0.01, &lo, &hi);
    span[q] = hi - lo;
    n++;
  }
  if (n == 0) return;
  fprintf(md, "\n**Fall times and the S3/S4 separations** %s the paper's %s %.0f %% (they are at most\n"
              "%.1f %% apart; the paper's values are read from its text).",
          worst <= AGREE_REL ? "agree with" : "differ from", worst <= AGREE_REL ? "to within" : "by more than",
          100.0 * AGREE_REL, 100.0 * worst);
  if (isfinite(t_at[0]) && isfinite(t_at[1]) && isfinite(t_at[2])) {
    double off = 0.0, narrow = INFINITY;
    for (int q = 0; q < 3; q++) {
      off = fmax(off, fabs(t_at[q] - PAPER_PEAK_T));
      narrow = fmin(narrow, span[q]);
    }
    fprintf(md, " The times of the maxima come out %+.0f %% (%s), %+.0f %% (%s) and %+.0f %% (%s)\n"
                "from 'near 1000 tau'; each stays within 1 %% of its maximum over at least %.0f tau (the table gives\n"
                "the spans), %s.",
            100.0 * (t_at[0] - PAPER_PEAK_T) / PAPER_PEAK_T, what[0], 100.0 * (t_at[1] - PAPER_PEAK_T) / PAPER_PEAK_T,
            what[1], 100.0 * (t_at[2] - PAPER_PEAK_T) / PAPER_PEAK_T, what[2], narrow,
            narrow >= off ? "wider than the largest difference in time: the time of such a peak is ill-defined at that level"
                          : "narrower than the largest difference in time");
  }
  const double in_l = short_spread(out, "order4", "default"), in_tol = short_spread(out, "stepperdopri5rtol1e-9", "default");
  if (isfinite(in_l) && isfinite(in_tol))
    fprintf(md, " Between L = 3 and L = 4 these numbers differ by at most %.0e relative, between the scene\n"
                "files' tolerance and dopri5 at rtol 1e-9 by %.0e (convergence.md): %s.",
            in_l, in_tol, fmax(in_l, in_tol) <= CONVERGED_REL ? "converged at the per-cent level" : "not converged at the per-cent level");
  fprintf(md, "\n");
}

/* S2's vertical excursion, as printed, under Rotne-Prager and under other readings. */
static void discuss_s2(FILE *md, const char *out, const ex_csv sh[4], const double fall[4]) {
  if (sh[1].nrow == 0) return;
  double t_at;
  const double m = ex_col_max(&sh[1], "dZ", 1, fall[1], &t_at);
  fprintf(md, "\n**S2's vertical excursion** %s: max |dZ| = %.2f d at t = %.0f tau, against the paper's about 3 d",
          m >= EXCURSION_FRACTION * S2_PAPER_MAX ? "is there as printed" : "is not there as printed", m, t_at);
  char rp[4200];
  ex_csv c;
  snprintf(rp, sizeof rp, "%s/precision/S2_1/observables.csv", out); /* model 1 of the precision part: rp */
  if (ex_csv_read(&c, rp) == 0) {
    fprintf(md, " (under Rotne-Prager, precision/S2_1: %.2f d up to t = 1000 tau)",
            ex_col_max(&c, "dZ", 1, INFINITY, &t_at));
    ex_csv_free(&c);
  }
  fprintf(md, ".");
  s2_result b = {0, NAN, NAN, NAN, NAN, NAN};
  const int best = s2_best(out, &b);
  if (best >= 0)
    fprintf(md, " s2_readings.md runs S2 under other readings of the printed initial condition (sign of phi, swapped or\n"
                "negated offsets, theta2 measured from -z): the closest to the paper's description is **%s**,\n"
                "with max |dZ| = %.2f d at t = %.0f tau. We keep the printed values as the scene and report both.",
            s2_readings[best].label, b.max, b.t_at);
  fprintf(md, "\n");
}

/* Contact times: against the paper, in the tolerance and in L. */
static void discuss_contact(FILE *md, const char *out, const ex_csv lo[4]) {
  const int ids[3] = {0, 1, 3};
  double dmin = INFINITY, dmax = -INFINITY;
  int n = 0;
  for (int q = 0; q < 3; q++) {
    const ex_csv *c = &lo[ids[q]];
    if (c->nrow == 0 || !(fabs(ex_csv_last(c, "dend") - 1.005) < 1e-6)) continue;
    const double d = (ex_csv_last(c, "t") - paper_contact[ids[q]]) / paper_contact[ids[q]];
    dmin = fmin(dmin, d), dmax = fmax(dmax, d);
    n++;
  }
  if (n == 3) {
    char range[96];
    if (dmax < 0.0)
      snprintf(range, sizeof range, "%.0f-%.0f %% earlier than", -100.0 * dmax, -100.0 * dmin);
    else if (dmin > 0.0)
      snprintf(range, sizeof range, "%.0f-%.0f %% later than", 100.0 * dmin, 100.0 * dmax);
    else
      snprintf(range, sizeof range, "between %+.0f and %+.0f %% from", 100.0 * dmin, 100.0 * dmax);
    fprintf(md, "\n**Contact times** of S1, S2 and S4 come out %s the paper's (S1: %.0f tau against about\n"
                "20000).", range, ex_csv_last(&lo[0], "t"));
  }
  /* S1 in the tolerance */
  static const char *const tol_runs[] = {"S1_long_ros34pw2_rtol1e-5", "S1_long_ros34pw2_rtol1e-6",
                                         "S1_long_ros34pw2_rtol1e-7", "S1_long_dopri5_rtol1e-7",
                                         "S1_long_dopri5_rtol1e-8"};
  double tmin = INFINITY, tmax = -INFINITY;
  int nt = 0;
  for (int k = 0; k < 5; k++) {
    const double t = contact_time(out, tol_runs[k]);
    if (isfinite(t)) tmin = fmin(tmin, t), tmax = fmax(tmax, t), nt++;
  }
  if (nt == 5)
    fprintf(md, " Over ros34pw2 at rtol 1e-5 ... 1e-7 and dopri5 at 1e-7, 1e-8 (convergence.md) S1's contact time\n"
                "varies by %.1e relative: %s.",
            (tmax - tmin) / tmin, (tmax - tmin) / tmin <= CONTACT_CONVERGED ? "converged in the tolerance" : "not converged in the tolerance");
  if (n == 3 || nt == 5)
    fprintf(md, " We cannot tell from the paper whether its long runs used another stopping distance,\n"
                "lubrication cut-off or material constants; with the printed model and settings our contact\n"
                "times are these.\n");
  /* S1 in L */
  double tl[NLONG_ORDERS];
  int nl = 0; /* contact times found for the first orders in a row */
  for (int k = 0; k < NLONG_ORDERS; k++) {
    char sub[64];
    snprintf(sub, sizeof sub, "S1_long_L%d", long_orders[k]);
    tl[k] = contact_time(out, sub);
    if (isfinite(tl[k]) && nl == k) nl++;
  }
  if (nl < NLONG_ORDERS) return;
  char list[256] = "";
  double lo4 = INFINITY, hi4 = -INFINITY, mean4 = 0.0;
  int n4 = 0, up = 1, down = 1;
  double prev = NAN;
  for (int k = 0; k < nl; k++) {
    snprintf(list + strlen(list), sizeof list - strlen(list), "%s%.0f (%s%d)", k ? (k == nl - 1 ? " and " : ", ") : "",
             tl[k], k ? "" : "L = ", long_orders[k]);
    if (long_orders[k] >= 4) {
      lo4 = fmin(lo4, tl[k]);
      hi4 = fmax(hi4, tl[k]);
      mean4 += tl[k];
      if (isfinite(prev)) up &= tl[k] > prev, down &= tl[k] < prev;
      prev = tl[k];
      n4++;
    }
  }
  mean4 /= n4;
  const double l3 = (tl[1] - mean4) / mean4, paper_d = (tl[1] - paper_contact[0]) / paper_contact[0];
  fprintf(md, "\nThe contact time is sensitive to the multipole order: S1 reaches contact at %s tau\n"
              "(convergence.md). From L = 4 on the values stay within %.1f %% of each other, %s;\n"
              "L = 3, the paper's order, comes out %.1f %% %s than their mean, %s our %.1f %% difference to\n"
              "the paper. We think the slow final approach is driven by weak hydrodynamic interactions that the\n"
              "truncation changes.\n",
          list, 100.0 * (hi4 - lo4) / mean4, up ? "rising with L" : down ? "falling with L" : "without a trend",
          100.0 * fabs(l3), l3 > 0 ? "later" : "earlier",
          fabs(l3) >= 0.5 * fabs(paper_d) && fabs(l3) <= 2.0 * fabs(paper_d) ? "comparable to"
          : fabs(l3) < 0.5 * fabs(paper_d)                                   ? "well below"
                                                                             : "well above",
          100.0 * fabs(paper_d));
}

/* S3 in the paper's model and with the contact repulsion. */
static void discuss_s3(FILE *md, const char *out, const ex_csv *rep) {
  char reason[64], tfin[64], gap[64], pair[64], d3[4096];
  snprintf(d3, sizeof d3, "%s/long/S3", out);
  ex_run_key(d3, "stop_reason", reason, sizeof reason);
  if (reason[0] == '\0') return;
  ex_run_key(d3, "t_final", tfin, sizeof tfin);
  ex_run_key(d3, "gap", gap, sizeof gap);
  ex_run_key(d3, "gap_pair", pair, sizeof pair);
  if (strcmp(reason, "gap_floor") == 0)
    fprintf(md, "\n**S3's long run** does not reach contact in the paper's model: the gap between two beads of\n"
                "different fibers shrinks without bound (nothing but lubrication keeps beads of different fibers\n"
                "apart). The run stops cleanly with the gap-floor status (`stop_reason = gap_floor` in\n"
                "long/S3/run.txt) at t = %.1f tau, when a gap fell to %.2e d (floor 1e-10 d), instead of grinding\n"
                "on until the gap is lost to round-off.\n",
                strtod(tfin, NULL), strtod(gap, NULL));
  else
    fprintf(md, "\n**S3's long run** in the paper's model ended with stop reason '%s' at t = %s tau.\n", reason, tfin);
  if (rep->nrow > 0) {
    const int reached = fabs(ex_csv_last(rep, "dend") - 1.005) < 1e-6;
    fprintf(md, "With the optional contact repulsion between beads of different fibers (`repulsion_force = 1`,\n"
                "`repulsion_range = 0.0005`: a force of one fiber's weight at contact, decaying over 5e-4 d; not\n"
                "the paper's model) the run in long/S3_repulsion %s.",
            reached ? "reaches contact (row 'S3 with contact repulsion' above)" : "does not reach contact either");
  }
  const double r6 = contact_time(out, "S3rep_long_ros34pw2_rtol1e-6"), r7 = contact_time(out, "S3rep_long_ros34pw2_rtol1e-7"),
               r8 = contact_time(out, "S3rep_long_ros34pw2_rtol1e-8"), d8 = contact_time(out, "S3rep_long_dopri5_rtol1e-8");
  /* where the loosest and the tightest run part: Delta H at 4000 and 5000 tau */
  double dev4 = NAN, dev5 = NAN;
  ex_csv a, b;
  char pa[4200], pb[4200];
  snprintf(pa, sizeof pa, "%s/convergence/S3rep_long_ros34pw2_rtol1e-6/observables.csv", out);
  snprintf(pb, sizeof pb, "%s/convergence/S3rep_long_dopri5_rtol1e-8/observables.csv", out);
  if (ex_csv_read(&a, pa) == 0 && ex_csv_read(&b, pb) == 0) {
    dev4 = fabs(ex_csv_interp(&a, "dH", 4000.0) - ex_csv_interp(&b, "dH", 4000.0));
    dev5 = fabs(ex_csv_interp(&a, "dH", 5000.0) - ex_csv_interp(&b, "dH", 5000.0));
  }
  ex_csv_free(&a);
  ex_csv_free(&b);
  if (isfinite(r6) && isfinite(r7) && isfinite(r8) && isfinite(d8) && isfinite(dev4) && isfinite(dev5)) {
    const double spread = fabs(r6 - d8) / d8;
    fprintf(md, " Its contact time is %.0f, %.0f and %.0f tau with ros34pw2 at rtol 1e-6, 1e-7, 1e-8 and\n"
                "%.0f tau with dopri5 at 1e-8 (convergence.md): at the scene files' tolerance it is %.1e relative off,\n"
                "%s, so the table's run uses dopri5 at rtol 1e-8. We think the episode of one fiber resting on the\n"
                "other (held by the stiff repulsion) amplifies the step errors: Delta H of the runs at ros34pw2\n"
                "rtol 1e-6 and dopri5 rtol 1e-8 differs by %.1e d at t = 4000 tau and by %.1e d at 5000 tau.",
            r6, r7, r8, d8, spread, spread > CONTACT_CONVERGED ? "not converged there" : "converged there", dev4, dev5);
  }
  fprintf(md, "\nThe repulsion's range must be short against the 0.005 d gap of the stopping criterion (an earlier\n"
              "experiment, not rerun by hf-paper: with 0.01 d the weakly attracting, aligned pair settled at an\n"
              "end-bead distance of about 1.07 d and never stopped).\n");
}

/* Terminal configurations: which pairs arrive aligned. */
static void discuss_terminal(FILE *md, const ex_csv lo[4]) {
  const int ids[3] = {0, 1, 3};
  const char *const names[4] = {"res_parallel", "res_horizontal", "res_perpendicular", "res_level"};
  const char *aligned[3], *turning[3];
  int na = 0, nt = 0;
  double res[3] = {0, 0, 0};
  for (int q = 0; q < 3; q++) {
    if (lo[ids[q]].nrow == 0) return;
    for (int k = 0; k < 4; k++) res[q] = fmax(res[q], fabs(ex_csv_last(&lo[ids[q]], names[k])));
    if (res[q] < ALIGNED_RESIDUAL)
      aligned[na++] = ex_scene_names[ids[q]];
    else
      turning[nt++] = ex_scene_names[ids[q]];
  }
  char la[32], lt[32];
  join(la, sizeof la, na, aligned);
  join(lt, sizeof lt, nt, turning);
  fprintf(md, "\n**Terminal configurations**: at the stopping moment (end beads 1.005 d apart) the largest aligned\n"
              "residual (parallel, horizontal, perpendicular, level) is %.1e for S1, %.1e for S2 and %.1e for S4\n"
              "(aligned: below %.0e).",
          res[0], res[1], res[2], ALIGNED_RESIDUAL);
  if (na) fprintf(md, " %s %s aligned.", la, na > 1 ? "arrive" : "arrives");
  if (nt) fprintf(md, " %s %s still turning into the aligned state when the end beads touch.", lt, nt > 1 ? "are" : "is");
  fprintf(md, "\n");
}

/* The discussion under the table: every conclusion from the runs DIR holds. */
static void discussion(FILE *md, const char *out, const ex_csv sh[4], const ex_csv lo[4], const ex_csv *rep,
                       const double fall[4]) {
  fprintf(md, "\n## Where we differ, and why we think so\n");
  discuss_short(md, out, sh, fall);
  discuss_s2(md, out, sh, fall);
  discuss_contact(md, out, lo);
  discuss_s3(md, out, rep);
  discuss_terminal(md, lo);
}

static void help(FILE *f) {
  fprintf(f,
          "usage: hf-paper [--out DIR] [--parts short,long,repulsion,s2,convergence,precision|pages]\n"
          "                (convergence = conv_short,conv_order,conv_s1_tol,conv_s3rep_tol) [--keep]\n"
          "                [--long-budget SECONDS]   (wall time per long run, default 900)\n"
          "\n"
          "Reproduces the paper's numerical section with the library's own runs (multipole\n"
          "order 3 with lubrication, the paper's material): S1-S4 over the short time (fall\n"
          "of 250 d) and the long time (until the closest end beads are 1.005 d apart),\n"
          "figures (gnuplot), the side-by-side table DIR/reproduction.md, convergence checks\n"
          "in L, tolerance, and the error against run time of the mobility models\n"
          "(DIR/precision.md). Default DIR: hf-paper-out (docs/paper only when named). Takes tens of minutes. --parts runs\n"
          "only the parts named (default all) and writes the pages from the runs DIR holds;\n"
          "--parts pages runs nothing and only rewrites the pages and figures. --keep does not\n"
          "make again a run whose folder holds a finished one (to continue an interrupted\n"
          "reproduction, or run parts side by side).\n");
}

int main(int argc, char **argv) {
  const char *out = "hf-paper-out", *parts = "short,long,repulsion,s2,convergence,precision";
  double budget = 900;
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--help") == 0 || strcmp(argv[i], "-h") == 0) {
      help(stdout);
      return 0;
    }
    if (strcmp(argv[i], "--keep") == 0) {
      keep_runs = 1;
      continue;
    }
    if (i + 1 >= argc) {
      fprintf(stderr, PROG ": %s needs a value\n", argv[i]);
      return 2;
    }
    if (strcmp(argv[i], "--out") == 0)
      out = argv[++i];
    else if (strcmp(argv[i], "--parts") == 0)
      parts = argv[++i];
    else if (strcmp(argv[i], "--long-budget") == 0) {
      if (!ex_real(PROG, "--long-budget", argv[++i], &budget)) return 2;
    }
    else {
      fprintf(stderr, PROG ": unknown option %s\n", argv[i]);
      return 2;
    }
  }
  const unsigned long_budget = (unsigned)fmax(1.0, budget);
  /* the parts to run, by exact name; "pages" alone runs nothing and rewrites
   * the pages from the runs DIR holds */
  /* convergence = conv_short (short time in L, tolerance, step), conv_order (S1's
   * contact time in L), conv_s1_tol and conv_s3rep_tol (contact times in the
   * tolerance): separate parts so that they can run side by side */
  static const char *const part_names[] = {"short",      "long",       "repulsion",   "s2",
                                           "convergence", "precision", "pages",       "conv_short",
                                           "conv_order", "conv_s1_tol", "conv_s3rep_tol"};
  enum { NPARTS = sizeof part_names / sizeof part_names[0] };
  int want[NPARTS] = {0};
  {
    char list[256];
    if (snprintf(list, sizeof list, "%s", parts) >= (int)sizeof list) {
      fprintf(stderr, PROG ": --parts is too long\n");
      return 2;
    }
    char *save = NULL;
    for (char *tok = strtok_r(list, ",", &save); tok; tok = strtok_r(NULL, ",", &save)) {
      size_t i = 0;
      while (i < NPARTS && strcmp(tok, part_names[i]) != 0) i++;
      if (i == NPARTS) {
        fprintf(stderr, PROG ": unknown part '%s' (short, long, repulsion, s2, convergence, precision, "
                        "pages, or conv_short, conv_order, conv_s1_tol, conv_s3rep_tol)\n", tok);
        return 2;
      }
      want[i] = 1;
    }
  }
  const int do_short = want[0], do_long = want[1], do_rep = want[2], do_s2 = want[3];
  const int do_prec = want[5];
  const unsigned conv = (want[4] ? CONV_SHORT | CONV_ORDER | CONV_S1_TOL | CONV_S3REP_TOL : 0u) |
                        (want[7] ? CONV_SHORT : 0u) | (want[8] ? CONV_ORDER : 0u) | (want[9] ? CONV_S1_TOL : 0u) |
                        (want[10] ? CONV_S3REP_TOL : 0u);
  if (ex_output_dir(PROG, out) != 0) return 1;
  char dir[4096];
  double fall[4] = {NAN, NAN, NAN, NAN};
  ex_run shortr[4], longr[4];
  ex_csv sh[4], lo[4];
  memset(sh, 0, sizeof sh);
  memset(lo, 0, sizeof lo);
  for (int s = 0; s < 4; s++) {
    snprintf(dir, sizeof dir, "%s/short/%s", out, ex_scene_names[s]);
    (void)ex_mkdirs(dir);
    if (do_short) {
      const char *kv[] = {"t_end", "1700", "dt_out", "4", "trajectory", "1", NULL};
      shortr[s] = run_scene(s, kv, dir);
      fprintf(stderr, PROG ": short %s: %.1f s\n", ex_scene_names[s], shortr[s].wall);
    }
    char path[4200];
    snprintf(path, sizeof path, "%s/observables.csv", dir);
    if (ex_csv_read(&sh[s], path) == 0) {
      fall[s] = ex_fall_time(&sh[s], 250.0);
      if (do_short) write_snapshots(dir, 68.0, isfinite(fall[s]) ? fall[s] : 1700.0);
    }
    snprintf(dir, sizeof dir, "%s/long/%s", out, ex_scene_names[s]);
    (void)ex_mkdirs(dir);
    if (do_long) {
      const char *kv[] = {"t_end", "40000", "dt_out", "10", "stop_dend", "1.005", NULL};
      longr[s] = run_scene_budget(s, kv, dir, long_budget);
      fprintf(stderr, PROG ": long %s: %s, %.1f s\n", ex_scene_names[s],
              longr[s].status == -2 ? "wall-time budget exhausted" : "done", longr[s].wall);
      write_terminal(dir);
    }
    snprintf(path, sizeof path, "%s/observables.csv", dir);
    ex_csv_read(&lo[s], path);
  }
  /* S3's long run with the optional contact repulsion (not the paper's model) */
  ex_csv rep;
  memset(&rep, 0, sizeof rep);
  {
    snprintf(dir, sizeof dir, "%s/long/S3_repulsion", out);
    (void)ex_mkdirs(dir);
    if (do_rep) {
      /* dopri5 at rtol 1e-8: at the scene files' ros34pw2 rtol 1e-6 this run's
       * contact time is not converged (convergence.md); dopri5 is the cheaper
       * of the two converged settings */
      const char *kv[] = {"t_end",   "40000", "dt_out", "10",   "stop_dend", "1.005", "stepper", "dopri5",
                          "rtol",    "1e-8",  "atol",   "1e-10", REPULSION_KV,         NULL};
      ex_run r = run_scene_budget(2, kv, dir, long_budget);
      fprintf(stderr, PROG ": long S3 with repulsion: %s, %.1f s\n", r.status == -2 ? "budget exhausted" : "done", r.wall);
      write_terminal(dir);
    }
    char p2[4200];
    snprintf(p2, sizeof p2, "%s/observables.csv", dir);
    ex_csv_read(&rep, p2);
  }
  paper_figures(out, fall, sh[0].nrow > 0 && sh[1].nrow > 0 && sh[2].nrow > 0 && sh[3].nrow > 0, lo[0].nrow > 0);
  /* the pages the discussion below quotes (S2 readings, convergence in L and
   * tolerance, precision) first, so that one run of this command writes it whole */
  if (do_s2) s2_runs(out);
  s2_page(out);
  convergence(out, long_budget, conv);
  if (do_prec) precision(out);
  /* the side-by-side table */
  char path[4200], stepper_text[128];
  scene_stepper_text(stepper_text, sizeof stepper_text);
  snprintf(path, sizeof path, "%s/reproduction.md", out);
  FILE *md = fopen(path, "w");
  if (!md) return 1;
  fprintf(md,
          "# Reproduction of the paper's numerical results\n\n"
          "Generated by `hf-paper` (libhydrofiber %s): every number below comes from runs of the\n"
          "library made by that command, which keeps each run's observables.csv, run.txt and final.scene\n"
          "beside this page (short/, long/, convergence/, precision/, s2_readings/; the repository keeps\n"
          "only the pages and figures), with the paper's settings: N = 4, A/(d^2 N m g) = 0.91809,\n"
          "k/(N m g/d) = 14.544, l0 = 1.01 d, multipole order L = 3 with lubrication, %s\n"
          "(the scene files' settings). The paper's values are read from its text (docs/model.md §7), not from tables.\n\n"
          "| statement | paper | ours | difference | note |\n|---|---|---|---|---|\n",
          hf_version_string(), stepper_text);
  for (int s = 0; s < 4; s++) {
    char what[64], pv[32];
    snprintf(what, sizeof what, "%s: time to fall 250 d", ex_scene_names[s]);
    snprintf(pv, sizeof pv, "about %.0f tau", paper_fall[s]);
    row(md, what, pv, fall[s], "tau", paper_fall[s], "");
  }
  if (sh[1].nrow) {
    double t_at;
    const double mz = ex_col_max(&sh[1], "dZ", 1, fall[1], &t_at);
    row(md, "S2: max abs(Delta Z) over the short time", "about 3 d", mz, "d", 3.0,
        "see the S2 section below");
    row(md, "S2: time of that maximum", "about 600 tau", t_at, "tau", 600, "see the S2 section below");
  }
  for (int s = 2; s < 4; s++)
    if (sh[s].nrow) {
      double t_at;
      char what[64];
      snprintf(what, sizeof what, "%s: max Delta H over the short time", ex_scene_names[s]);
      const double m = ex_col_max(&sh[s], "dH", 0, fall[s], &t_at);
      row(md, what, s == 2 ? "about 20 d" : "about 22 d", m, "d", paper_dh[s - 2], "");
      snprintf(what, sizeof what, "%s: time of that maximum", ex_scene_names[s]);
      double t_lo, t_hi;
      char note[128];
      ex_peak_span(&sh[s], "dH", 0, fall[s], m, t_at, 0.01, &t_lo, &t_hi);
      snprintf(note, sizeof note, "a broad maximum: Delta H within 1 %% of it from t = %.0f to %.0f tau", t_lo, t_hi);
      row(md, what, "near 1000 tau", t_at, "tau", 1000, note);
    }
  if (sh[3].nrow) {
    double t_at, t_lo, t_hi;
    char note[128];
    const double m = ex_col_max(&sh[3], "dZ", 1, fall[3], &t_at);
    row(md, "S4: max abs(Delta Z) over the short time", "about 12 d", m, "d", 12, "");
    ex_peak_span(&sh[3], "dZ", 1, fall[3], m, t_at, 0.01, &t_lo, &t_hi);
    snprintf(note, sizeof note, "a broad maximum: abs(Delta Z) within 1 %% of it from t = %.0f to %.0f tau", t_lo, t_hi);
    row(md, "S4: time of that maximum", "near 1000 tau", t_at, "tau", 1000, note);
  }
  for (int s = 0; s < 4; s++)
    if (lo[s].nrow) {
      const double tl = ex_csv_last(&lo[s], "t"), dl = ex_csv_last(&lo[s], "dend");
      const int reached = fabs(dl - 1.005) < 1e-6;
      char what[64], pv[32];
      snprintf(what, sizeof what, "%s: contact time (closest end beads 1.005 d)", ex_scene_names[s]);
      snprintf(pv, sizeof pv, "about %.0f tau", paper_contact[s]);
      char why[256] = "the run did not reach contact: see the long-time section", reason[64], gap[64], dirl[4096];
      snprintf(dirl, sizeof dirl, "%s/long/%s", out, ex_scene_names[s]);
      ex_run_key(dirl, "stop_reason", reason, sizeof reason);
      ex_run_key(dirl, "gap", gap, sizeof gap);
      if (!reached && strcmp(reason, "gap_floor") == 0)
        snprintf(why, sizeof why, "no contact: stopped with the gap-floor status at t = %.0f tau (gap %.1e d): see the long-time section",
                 tl, strtod(gap, NULL));
      row(md, what, pv, reached ? tl : NAN, "tau", paper_contact[s],
          reached ? (tl < paper_contact[s] ? "earlier than the paper: see the long-time section"
                                      : "later than the paper: see the long-time section")
                  : why);
      if (reached) {
        const size_t r = lo[s].nrow - 1;
        const double dx = ex_csv_at(&lo[s], r, "xc1") - ex_csv_at(&lo[s], r, "xc2");
        const double dy = ex_csv_at(&lo[s], r, "yc1") - ex_csv_at(&lo[s], r, "yc2");
        const double dz = ex_csv_at(&lo[s], r, "zc1") - ex_csv_at(&lo[s], r, "zc2");
        snprintf(what, sizeof what, "%s: terminal abs(r_c1 - r_c2)", ex_scene_names[s]);
        row(md, what, "close to 1 d", sqrt(dx * dx + dy * dy + dz * dz), "d", 1.0, "");
        fprintf(md, "| %s: aligned residuals (parallel, horizontal, perpendicular, level) | 0 (aligned) | %.1e, %.1e, %.1e, %.1e | | |\n",
                ex_scene_names[s], ex_csv_at(&lo[s], r, "res_parallel"), ex_csv_at(&lo[s], r, "res_horizontal"),
                ex_csv_at(&lo[s], r, "res_perpendicular"), ex_csv_at(&lo[s], r, "res_level"));
      }
    }
  if (rep.nrow) {
    const size_t r = rep.nrow - 1;
    const double tl = ex_csv_at(&rep, r, "t"), dl = ex_csv_at(&rep, r, "dend");
    const int reached = fabs(dl - 1.005) < 1e-6;
    row(md, "S3 with contact repulsion (F0 = N m g, lambda = 5e-4 d; dopri5 rtol 1e-8): contact time", "about 9100 tau",
        reached ? tl : NAN, "tau", 9100, reached ? "not the paper's model: see the long-time section" : "did not reach contact");
    if (reached) {
      const double dx = ex_csv_at(&rep, r, "xc1") - ex_csv_at(&rep, r, "xc2");
      const double dy = ex_csv_at(&rep, r, "yc1") - ex_csv_at(&rep, r, "yc2");
      const double dz = ex_csv_at(&rep, r, "zc1") - ex_csv_at(&rep, r, "zc2");
      row(md, "S3 with repulsion: terminal abs(r_c1 - r_c2)", "close to 1 d", sqrt(dx * dx + dy * dy + dz * dz), "d", 1.0, "");
      fprintf(md, "| S3 with repulsion: aligned residuals | 0 (aligned) | %.1e, %.1e, %.1e, %.1e | | |\n",
              ex_csv_at(&rep, r, "res_parallel"), ex_csv_at(&rep, r, "res_horizontal"),
              ex_csv_at(&rep, r, "res_perpendicular"), ex_csv_at(&rep, r, "res_level"));
    }
  }
  fprintf(md, "\nFigures: short_thetat.png, short_dH_dZ.png, snapshots_S1..S4.png%s.\n",
          lo[0].nrow ? ", long_dtheta_dH_dZ.png, long_terminal.png" : "");
  discussion(md, out, sh, lo, &rep, fall);
  fprintf(md, "\nFurther pages (generated by the same command): s2_readings.md (S2 under other readings of\n"
              "its initial condition), convergence.md (our numbers in L, tolerance), precision.md (error\n"
              "against run time of the mobility models).\n");
  fclose(md);
  ex_csv_free(&rep);
  for (int s = 0; s < 4; s++) {
    ex_csv_free(&sh[s]);
    ex_csv_free(&lo[s]);
  }
  fprintf(stderr, PROG ": wrote %s\n", path);
  return 0;
}
