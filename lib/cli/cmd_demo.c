/* hydrofiber demo: the paper's scenes S1-S4 over the short time, CSVs and figures. */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>

#include "cli.h"
#include "hydrofiber.h"

/* The scene files examples/scenes/S?.scene, embedded at build time. */
extern const char demo_scene_S1[], demo_scene_S2[], demo_scene_S3[], demo_scene_S4[];

static void help(FILE *f) {
  fprintf(f,
          "usage: hydrofiber demo [--out DIR] [--t-end T] [--mobility MODEL]\n"
          "\n"
          "Runs the paper's scenes S1-S4 (two fibers of 4 beads, the paper's material and\n"
          "initial conditions) to T = 1600 tau with the best mobility model the library has\n"
          "(multipole order 3 with lubrication), writes DIR/S?/observables.csv (and run.txt,\n"
          "final.scene) and, when gnuplot is installed, the figures DIR/thetat.png (theta~_i\n"
          "of S1 and S2), DIR/dH.png and DIR/dZ.png (S1-S4) and DIR/S?/observables.png.\n"
          "Prints the time each scene needs to fall 250 d and the wall time.\n"
          "\n"
          "  --out DIR         output directory (default: hydrofiber-demo); the demo\n"
          "                    replaces its own DIR/S1..S4 and figures there\n"
          "  --t-end T         end time (default 1600)\n"
          "  --mobility MODEL  multipole, rp or free (default multipole)\n"
          "\n"
          "The paper's full reproduction is the example program hf-paper (examples/paper/).\n");
}

/* Time at which the pair's mean centre height first reaches -depth, from the
 * CSV (linear interpolation between rows); NAN if never. */
static double fall_time(const char *csv, double depth) {
  FILE *f = fopen(csv, "r");
  if (f == NULL) return NAN;
  char line[4096];
  int it = -1, iz1 = -1, iz2 = -1;
  if (fgets(line, sizeof line, f)) {
    int col = 0;
    for (char *save = NULL, *tok = strtok_r(line, ",\n", &save); tok; tok = strtok_r(NULL, ",\n", &save), col++) {
      if (strcmp(tok, "t") == 0) it = col;
      if (strcmp(tok, "zc1") == 0) iz1 = col;
      if (strcmp(tok, "zc2") == 0) iz2 = col;
    }
  }
  double result = NAN, tp = NAN, zp = NAN;
  while (it >= 0 && iz1 >= 0 && iz2 >= 0 && fgets(line, sizeof line, f)) {
    double v[64];
    int col = 0;
    for (char *save = NULL, *tok = strtok_r(line, ",\n", &save); tok && col < 64; tok = strtok_r(NULL, ",\n", &save))
      v[col++] = strtod(tok, NULL);
    if (col <= it || col <= iz1 || col <= iz2) break;
    const double t = v[it], z = 0.5 * (v[iz1] + v[iz2]);
    if (z <= -depth) {
      result = isnan(zp) ? t : tp + (t - tp) * (-depth - zp) / (z - zp);
      break;
    }
    tp = t;
    zp = z;
  }
  fclose(f);
  return result;
}

/* Column `name` of a CSV file, rows in order: *n values (NULL if missing). */
static double *csv_column(const char *csv, const char *name, size_t *n) {
  *n = 0;
  FILE *f = fopen(csv, "r");
  if (f == NULL) return NULL;
  char line[4096];
  int want = -1;
  if (fgets(line, sizeof line, f)) {
    int col = 0;
    for (char *save = NULL, *tok = strtok_r(line, ",\n", &save); tok; tok = strtok_r(NULL, ",\n", &save), col++)
      if (strcmp(tok, name) == 0) want = col;
  }
  size_t cap = 0;
  double *v = NULL;
  while (want >= 0 && fgets(line, sizeof line, f)) {
    int col = 0;
    char *save = NULL, *tok = strtok_r(line, ",\n", &save);
    while (tok && col < want) {
      tok = strtok_r(NULL, ",\n", &save);
      col++;
    }
    if (tok == NULL) break;
    if (*n == cap) {
      cap = cap ? 2 * cap : 1024;
      double *nv = realloc(v, cap * sizeof *nv);
      if (nv == NULL) break;
      v = nv;
    }
    v[(*n)++] = strtod(tok, NULL);
  }
  fclose(f);
  if (*n == 0) {
    free(v);
    return NULL;
  }
  return v;
}

/* True when two curves lie on each other in a figure: same rows, every value
 * within 1e-3 of the curves' range (a line width at most). */
static int coincide(const char *csv_a, const char *col_a, const char *csv_b, const char *col_b) {
  size_t na, nb;
  double *a = csv_column(csv_a, col_a, &na), *b = csv_column(csv_b, col_b, &nb);
  int same = a != NULL && b != NULL && na == nb;
  double lo = INFINITY, hi = -INFINITY, diff = 0.0;
  for (size_t i = 0; same && i < na; i++) {
    if (isnan(a[i]) != isnan(b[i])) same = 0;
    if (isnan(a[i]) || isnan(b[i])) continue;
    lo = fmin(lo, fmin(a[i], b[i]));
    hi = fmax(hi, fmax(a[i], b[i]));
    diff = fmax(diff, fabs(a[i] - b[i]));
  }
  free(a);
  free(b);
  return same && diff <= 1e-3 * fmax(hi - lo, 1e-12);
}

/* The plot command of theta~ of both fibers of scene s; a second fiber lying
 * on the first (S1's mirror symmetry) is drawn dashed on top and says so. */
static void theta_plot(FILE *g, const char *dir, const char *s) {
  char csv[4200];
  snprintf(csv, sizeof csv, "%s/%s/observables.csv", dir, s);
  const int same = coincide(csv, "thetat1", csv, "thetat2");
  fprintf(g,
          "plot '%s/observables.csv' u 't':'thetat1' w l lw %s lc rgb '#9ecae1' t 'fiber 1', "
          "'' u 't':'thetat2' w l dt 2 lw 1.5 lc rgb '#08519c' t '%s'\n",
          s, same ? "6" : "1.5", same ? "fiber 2 (dashed, on fiber 1: mirror symmetry)" : "fiber 2");
}

/* The ΔH or ΔZ plot of S1-S4; a curve lying on an earlier scene's says so. */
static void pair_plot(FILE *g, const char *dir, const char *col) {
  static const char *const sc[4] = {"S1", "S2", "S3", "S4"};
  static const char *const style[4] = {"lw 5 lc rgb '#fdae6b'", "lw 2 lc rgb '#3182bd'",
                                       "lw 2 dt 2 lc rgb '#31a354'", "lw 2 dt 4 lc rgb '#756bb1'"};
  fprintf(g, "plot ");
  for (int i = 0; i < 4; i++) {
    char a[4200], title[64];
    snprintf(a, sizeof a, "%s/%s/observables.csv", dir, sc[i]);
    snprintf(title, sizeof title, "%s", sc[i]);
    for (int j = 0; j < i; j++) {
      char b[4200];
      snprintf(b, sizeof b, "%s/%s/observables.csv", dir, sc[j]);
      if (coincide(a, col, b, col)) {
        snprintf(title, sizeof title, "%s (on %s)", sc[i], sc[j]);
        break;
      }
    }
    fprintf(g, "%s'%s/observables.csv' u 't':'%s' w l %s t '%s'", i ? ", " : "", sc[i], col, style[i], title);
  }
  fprintf(g, "\n");
}

/* "multipole L = 3 + lubrication, ros34pw2 rtol 1e-6": the model and settings of scene sc. */
static void describe(hf_scene *sc, char *buf, size_t len) {
  char mob[32] = "", ord[8] = "", lub[8] = "", stp[32] = "", rtol[32] = "";
  hf_scene_get(sc, "mobility", mob, sizeof mob);
  hf_scene_get(sc, "order", ord, sizeof ord);
  hf_scene_get(sc, "lubrication", lub, sizeof lub);
  hf_scene_get(sc, "stepper", stp, sizeof stp);
  hf_scene_get(sc, "rtol", rtol, sizeof rtol);
  if (strcmp(mob, "multipole") == 0)
    snprintf(buf, len, "multipole L = %s%s, %s rtol %s", ord, strcmp(lub, "on") == 0 ? " + lubrication" : "", stp, rtol);
  else
    snprintf(buf, len, "%s, %s rtol %s", strcmp(mob, "free") == 0 ? "free draining" : "Rotne–Prager–Yamakawa", stp, rtol);
}

/* The figures: 0, 1 without gnuplot, -1 on failure. */
static int plot(const char *dir, const char *model) {
  char path[4096];
  snprintf(path, sizeof path, "%s/figures.gp", dir);
  FILE *g = fopen(path, "w");
  if (g == NULL) return -1;
  fprintf(g,
          "# gnuplot script written by 'hydrofiber demo'; run it in this directory\n"
          "set encoding utf8\n"
          "set datafile separator ','\n"
          "set datafile missing 'nan'\n"
          "set terminal pngcairo size 1400,520 noenhanced font ',11'\n"
          "set grid\nset xlabel 't / τ'\n"
          "set key outside bottom center horizontal\n"
          "set output 'thetat.png'\n"
          "set multiplot layout 1,2 title 'Projected angle θ̃ of each fiber (paper S1, S2; %s)'\n"
          "set ylabel 'θ̃ / °'\n",
          model);
  fprintf(g, "set title 'S1'\n");
  theta_plot(g, dir, "S1");
  fprintf(g, "set title 'S2'\n");
  theta_plot(g, dir, "S2");
  fprintf(g,
          "unset multiplot\n"
          "set terminal pngcairo size 900,560 noenhanced font ',11'\n"
          "set key outside right top vertical\n"
          "set output 'dH.png'\nset title \"Horizontal distance ΔH of the fiber centres, scenes S1–S4\\n%s\"\n"
          "set ylabel 'ΔH / d'\n",
          model);
  pair_plot(g, dir, "dH");
  fprintf(g, "set output 'dZ.png'\nset title \"Height difference ΔZ = z₁ − z₂ of the fiber centres, scenes S1–S4\\n%s\"\n"
             "set ylabel 'ΔZ / d'\n",
          model);
  pair_plot(g, dir, "dZ");
  fprintf(g,
          "set terminal pngcairo size 1400,480 noenhanced font ',11'\n"
          "do for [s in 'S1 S2 S3 S4'] {\n"
          "  set output s.'/observables.png'\n  set multiplot layout 1,3 title s.' (%s)'\n"
          "  set title 'θ̃ (wide: fiber 1, dashed: fiber 2)'\n  set ylabel 'θ̃ / °'\n"
          "  plot s.'/observables.csv' u 't':'thetat1' w l lw 4 lc rgb '#9ecae1' notitle, '' u 't':'thetat2' w l dt 2 lw 1.5 lc rgb '#08519c' notitle\n"
          "  set title 'ΔH'\n  set ylabel 'ΔH / d'\n  plot s.'/observables.csv' u 't':'dH' w l lw 1.5 notitle\n"
          "  set title 'ΔZ'\n  set ylabel 'ΔZ / d'\n"
          "  set yrange [*<-0.5:0.5<*]  # at least ±0.5 d: S1's ΔZ = 0 by symmetry is not blown up to round-off\n"
          "  plot s.'/observables.csv' u 't':'dZ' w l lw 1.5 notitle\n"
          "  set autoscale y\n  unset multiplot\n}\n",
          model);
  if (fclose(g) != 0) return -1;
  return cli_gnuplot(dir, "figures.gp"); /* without a shell (lib/cli/gnuplot.c) */
}

/* S2 is where our runs and the paper differ most: say so, with the number, and where it is discussed. */
static void s2_note(const char *outdir) {
  char csv[4200];
  snprintf(csv, sizeof csv, "%s/S2/observables.csv", outdir);
  size_t n, nt;
  double *z = csv_column(csv, "dZ", &n), *t = csv_column(csv, "t", &nt);
  if (z != NULL && t != NULL && n == nt) {
    size_t k = 0;
    for (size_t i = 1; i < n; i++)
      if (fabs(z[i]) > fabs(z[k])) k = i;
    printf("S2: max |ΔZ| = %.2f d at t = %.0f τ, where the paper shows about 3 d near 600 τ: "
           "docs/paper/reproduction.md (section S2) discusses the difference\n",
           fabs(z[k]), t[k]);
  }
  free(z);
  free(t);
}

int cmd_demo(int argc, char **argv) {
  const char *outdir = "hydrofiber-demo", *t_end = "1600", *mobility = "multipole";
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      help(stdout);
      return 0;
    }
    const char *val = i + 1 < argc ? argv[i + 1] : NULL;
    if (val == NULL) {
      fprintf(stderr, "hydrofiber demo: unknown argument or missing value: %s\n", a);
      return 2;
    }
    if (strcmp(a, "--out") == 0)
      outdir = val;
    else if (strcmp(a, "--t-end") == 0)
      t_end = val;
    else if (strcmp(a, "--mobility") == 0)
      mobility = val;
    else {
      fprintf(stderr, "hydrofiber demo: unknown option %s (see --help)\n", a);
      return 2;
    }
    i++;
  }
  if (cli_output_dir("hydrofiber demo", outdir) != 0) return 1;
  const char *names[4] = {"S1", "S2", "S3", "S4"};
  const char *texts[4] = {demo_scene_S1, demo_scene_S2, demo_scene_S3, demo_scene_S4};
  const double w0 = cli_wall_now();
  printf("hydrofiber %s demo: scenes S1-S4, mobility %s, t_end %s tau (replacing %s/S1..S4 of an earlier demo)\n",
         hf_version_string(), mobility, t_end, outdir);
  printf("%-5s %-16s %-14s %s\n", "scene", "fall 250 d (tau)", "wall time (s)", "outputs");
  int status = 0;
  char model[160] = "";
  for (int s = 0; s < 4; s++) {
    hf_scene *sc = NULL;
    const char *msg;
    char dir[4096], csv[4200];
    snprintf(dir, sizeof dir, "%s/%s", outdir, names[s]);
    if (hf_scene_create(&sc) != HF_OK) return 1;
    if (hf_scene_parse_string(sc, texts[s], names[s]) != HF_OK || hf_scene_set(sc, "t_end", t_end) != HF_OK ||
        hf_scene_set(sc, "mobility", mobility) != HF_OK) {
      hf_scene_last_error(sc, &msg);
      fprintf(stderr, "hydrofiber demo: %s\n", msg);
      hf_scene_destroy(&sc);
      return 2;
    }
    if (s == 0) describe(sc, model, sizeof model);
    cli_progress prog;
    cli_progress_init(&prog, names[s]);
    const double ws = cli_wall_now();
    int rc = hf_scene_run(sc, dir, cli_progress_cb, &prog, NULL, NULL);
    cli_progress_done(&prog);
    if (rc != HF_OK) {
      hf_scene_last_error(sc, &msg);
      fprintf(stderr, "hydrofiber demo: %s: %s\n", names[s], msg);
      status = 1;
    }
    snprintf(csv, sizeof csv, "%s/observables.csv", dir);
    const double tf = fall_time(csv, 250.0);
    char ftxt[32];
    if (isnan(tf))
      snprintf(ftxt, sizeof ftxt, "not reached");
    else
      snprintf(ftxt, sizeof ftxt, "%.1f", tf);
    printf("%-5s %-16s %-14.2f %s\n", names[s], ftxt, cli_wall_now() - ws, csv);
    fflush(stdout);
    hf_scene_destroy(&sc);
  }
  s2_note(outdir);
  const int pl = plot(outdir, model);
  if (pl == 0)
    printf("figures: %s/thetat.png %s/dH.png %s/dZ.png %s/S?/observables.png\n", outdir, outdir, outdir, outdir);
  else if (pl == 1)
    printf("gnuplot not found: wrote the CSVs only (install gnuplot for the figures)\n");
  else {
    fprintf(stderr, "hydrofiber demo: gnuplot failed; the CSVs are in %s\n", outdir);
    status = 1;
  }
  printf("demo wall time: %.2f s\n", cli_wall_now() - w0);
  return status;
}
