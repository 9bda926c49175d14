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

static double wall(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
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

/* The figures: 0, 1 without gnuplot, -1 on failure. */
static int plot(const char *dir) {
  char path[4096];
  snprintf(path, sizeof path, "%s/figures.gp", dir);
  FILE *g = fopen(path, "w");
  if (g == NULL) return -1;
  fprintf(g,
          "# gnuplot script written by 'hydrofiber demo'; run it in this directory\n"
          "set datafile separator ','\n"
          "set datafile missing 'nan'\n"
          "set terminal pngcairo size 1400,450 noenhanced font ',11'\n"
          "set grid\nset xlabel 't / tau'\n"
          "set output 'thetat.png'\nset multiplot layout 1,2\n"
          "set ylabel 'theta~ / deg'\n"
          "set title 'S1'\nplot 'S1/observables.csv' u 't':'thetat1' w l t 'fiber 1', '' u 't':'thetat2' w l dt 2 t 'fiber 2'\n"
          "set title 'S2'\nplot 'S2/observables.csv' u 't':'thetat1' w l t 'fiber 1', '' u 't':'thetat2' w l dt 2 t 'fiber 2'\n"
          "unset multiplot\n"
          "set terminal pngcairo size 800,500 noenhanced font ',11'\nset title ''\n"
          "set output 'dH.png'\nset ylabel 'Delta H / d'\n"
          "plot for [s in 'S1 S2 S3 S4'] s.'/observables.csv' u 't':'dH' w l t s\n"
          "set output 'dZ.png'\nset ylabel 'Delta Z / d'\n"
          "plot for [s in 'S1 S2 S3 S4'] s.'/observables.csv' u 't':'dZ' w l t s\n"
          "set terminal pngcairo size 1400,450 noenhanced font ',11'\n"
          "do for [s in 'S1 S2 S3 S4'] {\n"
          "  set output s.'/observables.png'\n  set multiplot layout 1,3 title s\n"
          "  set ylabel 'theta~ / deg'\n  plot s.'/observables.csv' u 't':'thetat1' w l t 'fiber 1', '' u 't':'thetat2' w l dt 2 t 'fiber 2'\n"
          "  set ylabel 'Delta H / d'\n  plot s.'/observables.csv' u 't':'dH' w l notitle\n"
          "  set ylabel 'Delta Z / d'\n  plot s.'/observables.csv' u 't':'dZ' w l notitle\n"
          "  unset multiplot\n}\n");
  if (fclose(g) != 0) return -1;
  return cli_gnuplot(dir, "figures.gp");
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
  const double w0 = wall();
  printf("hydrofiber %s demo: scenes S1-S4, mobility %s, t_end %s tau (replacing %s/S1..S4 of an earlier demo)\n",
         hf_version_string(), mobility, t_end, outdir);
  printf("%-5s %-16s %-14s %s\n", "scene", "fall 250 d (tau)", "wall time (s)", "outputs");
  int status = 0;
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
    cli_progress prog;
    cli_progress_init(&prog, names[s]);
    const double ws = wall();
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
    printf("%-5s %-16s %-14.2f %s\n", names[s], ftxt, wall() - ws, csv);
    fflush(stdout);
    hf_scene_destroy(&sc);
  }
  const int pl = plot(outdir);
  if (pl == 0)
    printf("figures: %s/thetat.png %s/dH.png %s/dZ.png %s/S?/observables.png\n", outdir, outdir, outdir, outdir);
  else if (pl == 1)
    printf("gnuplot not found: wrote the CSVs only (install gnuplot for the figures)\n");
  else {
    fprintf(stderr, "hydrofiber demo: gnuplot failed; the CSVs are in %s\n", outdir);
    status = 1;
  }
  printf("demo wall time: %.2f s\n", wall() - w0);
  return status;
}
