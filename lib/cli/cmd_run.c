/* hydrofiber run: run a scene file. Command line beats scene file beats default. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "hydrofiber.h"

/* Options that set a scene key: option name, key. */
static const char *const option_keys[][2] = {
    {"--t-end", "t_end"},   {"--mobility", "mobility"}, {"--stepper", "stepper"},
    {"--rtol", "rtol"},     {"--atol", "atol"},         {"--dt-out", "dt_out"},
    {"--stop-dend", "stop_dend"}, {"--dt", "dt"}, {"--order", "order"}, {"--lubrication", "lubrication"},
    {"--checkpoint-every", "checkpoint_every"},
    {"--gap-floor", "gap_floor"},
    {"--pairs", "pairs"},
};
#define NOPT (sizeof option_keys / sizeof option_keys[0])

static void help(FILE *f) {
  hf_scene *d = NULL;
  hf_scene_create(&d);
  char v[NOPT][64];
  for (size_t i = 0; i < NOPT; i++)
    if (hf_scene_get(d, option_keys[i][1], v[i], sizeof v[i]) != HF_OK) snprintf(v[i], 64, "?");
  hf_scene_destroy(&d);
  fprintf(f,
          "usage: hydrofiber run SCENE [options]\n"
          "\n"
          "Runs a scene file and writes into DIR: observables.csv (a row every dt_out and\n"
          "at the stop), run.txt (resolved parameters, version, models, statistics),\n"
          "final.scene (resume with 'hydrofiber run DIR/final.scene'), pairs.csv (the\n"
          "pair observables of every selected pair of fibers, see --pairs) and, with\n"
          "--trajectory, trajectory.xyz (extended XYZ). Options may come before or after\n"
          "SCENE; they override the scene file, which overrides the defaults.\n"
          "\n"
          "  --out DIR          output directory (default: out)\n"
          "  --t-end T          end time (default %s)\n"
          "  --mobility MODEL   multipole, rp or free (default %s)\n"
          "  --order L          multipole order 1..16 (default %s)\n"
          "  --lubrication S    on or off, for the multipole model (default %s)\n"
          "  --stepper NAME     euler, rk4, dopri5 or ros34pw2 (default %s)\n"
          "  --rtol R           relative tolerance (default %s)\n"
          "  --atol A           absolute tolerance (default %s)\n"
          "  --dt DT            fixed step of euler/rk4; first step of dopri5 (default %s = auto)\n"
          "  --dt-out DT        output interval (default %s)\n"
          "  --stop-dend D      stop when the closest end beads are D apart (default %s = never)\n"
          "  --gap-floor G      stop (exit status 3) when a surface gap between beads that\n"
          "                     are not bonded neighbours falls below G (default %s; 0 = never)\n"
          "  --pairs SEL        pairs of DIR/pairs.csv (a row per output time and pair):\n"
          "                     all, none, or i-j,k-l,... (fibers from 1); default %s =\n"
          "                     all pairs up to 16 fibers, none above\n"
          "  --trajectory       also write trajectory.xyz\n"
          "  --checkpoint-every T  write DIR/checkpoint (atomically) at the first output\n"
          "                     time after every multiple of T (default %s = never)\n"
          "  --resume           continue the run in DIR from DIR/checkpoint: give the same\n"
          "                     scene and options (t_end and --checkpoint-every may change);\n"
          "                     the outputs are as if the run had never stopped (a\n"
          "                     refused resume, e.g. another scene, changes no file)\n"
          "  --set KEY=VALUE    set any scene key (see docs/guide.md, section 5)\n"
          "\n"
          "Exit status: 0 when the run reached t_end or the stop distance; 1 when it\n"
          "failed (message on stderr, run.txt and final.scene written); 2 for a usage\n"
          "error; 3 when it stopped at the gap floor (the pair, its gap and the time on\n"
          "stderr and in run.txt; final.scene holds the last accepted state).\n",
          v[0], v[1], v[8], v[9], v[2], v[3], v[4], v[7], v[5], v[6], v[11], v[12], v[10]);
}

int cmd_run(int argc, char **argv) {
  const char *scene_path = NULL, *outdir = "out";
  /* collect overrides first: they are applied after the scene file is read */
  const char **ok = calloc((size_t)argc + 1, sizeof *ok), **ov = calloc((size_t)argc + 1, sizeof *ov);
  char(*keybuf)[64] = calloc((size_t)argc + 1, sizeof *keybuf);
  size_t nov = 0;
  int status = 2, resume = 0;
  if (!ok || !ov || !keybuf) {
    fprintf(stderr, "hydrofiber run: out of memory\n");
    goto out;
  }
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i];
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      help(stdout);
      status = 0;
      goto out;
    }
    if (strcmp(a, "--resume") == 0) {
      resume = 1;
      continue;
    }
    if (strcmp(a, "--trajectory") == 0) {
      ok[nov] = "trajectory";
      ov[nov++] = "1";
      continue;
    }
    if (strncmp(a, "--", 2) != 0 || a[2] == '\0') {
      if (scene_path) {
        fprintf(stderr, "hydrofiber run: more than one scene file ('%s', '%s')\n", scene_path, a);
        goto out;
      }
      scene_path = a;
      continue;
    }
    char name[64];
    const char *eq = strchr(a, '=');
    size_t l = eq ? (size_t)(eq - a) : strlen(a);
    if (l >= sizeof name) l = sizeof name - 1;
    memcpy(name, a, l);
    name[l] = '\0';
    const char *val = eq ? eq + 1 : (i + 1 < argc ? argv[++i] : NULL);
    if (val == NULL) {
      fprintf(stderr, "hydrofiber run: %s needs a value\n", name);
      goto out;
    }
    if (strcmp(name, "--out") == 0) {
      outdir = val;
      continue;
    }
    if (strcmp(name, "--set") == 0) {
      const char *e2 = strchr(val, '=');
      if (e2 == NULL || e2 == val) {
        fprintf(stderr, "hydrofiber run: --set needs KEY=VALUE, got '%s'\n", val);
        goto out;
      }
      const size_t kl = (size_t)(e2 - val);
      if (kl >= sizeof keybuf[0]) {
        fprintf(stderr, "hydrofiber run: --set key too long\n");
        goto out;
      }
      memcpy(keybuf[nov], val, kl);
      keybuf[nov][kl] = '\0';
      ok[nov] = keybuf[nov];
      ov[nov++] = e2 + 1;
      continue;
    }
    size_t k = 0;
    while (k < NOPT && strcmp(option_keys[k][0], name) != 0) k++;
    if (k == NOPT) {
      fprintf(stderr, "hydrofiber run: unknown option %s (see --help)\n", name);
      goto out;
    }
    ok[nov] = option_keys[k][1];
    ov[nov++] = val;
  }
  if (scene_path == NULL) {
    fprintf(stderr, "hydrofiber run: no scene file given (see --help)\n");
    goto out;
  }
  hf_scene *sc = NULL;
  if (hf_scene_create(&sc) != HF_OK) goto out;
  const char *msg;
  if (hf_scene_load_file(sc, scene_path) != HF_OK) {
    hf_scene_last_error(sc, &msg);
    fprintf(stderr, "hydrofiber run: %s\n", msg);
    hf_scene_destroy(&sc);
    status = 1;
    goto out;
  }
  for (size_t i = 0; i < nov; i++)
    if (hf_scene_set(sc, ok[i], ov[i]) != HF_OK) {
      hf_scene_last_error(sc, &msg);
      fprintf(stderr, "hydrofiber run: option for '%s': %s\n", ok[i], msg);
      hf_scene_destroy(&sc);
      goto out;
    }
  /* the paper's values a scene leaves out still run in 0.x, but not silently */
  for (size_t i = 0; i < hf_scene_num_warnings(sc); i++) {
    char w[256];
    if (hf_scene_warning(sc, i, w, sizeof w) == HF_OK) fprintf(stderr, "hydrofiber run: %s: warning: %s\n", scene_path, w);
  }
  cli_progress prog;
  cli_progress_init(&prog, scene_path);
  double tf = 0.0;
  int stop = 0;
  int rc = resume ? hf_scene_resume(sc, outdir, cli_progress_cb, &prog, &tf, &stop)
                  : hf_scene_run(sc, outdir, cli_progress_cb, &prog, &tf, &stop);
  cli_progress_done(&prog);
  if (rc != HF_OK) {
    hf_scene_last_error(sc, &msg);
    fprintf(stderr, "hydrofiber run: %s\n", msg);
    status = 1;
  } else if (stop == HF_STOP_GAP_FLOOR) {
    /* the message naming the pair is the record's (run.txt) */
    char line[1024] = "", path[4096];
    snprintf(path, sizeof path, "%s/run.txt", outdir);
    FILE *info = fopen(path, "r");
    while (info && fgets(line, sizeof line, info) && strncmp(line, "message = surface gap", 21) != 0) line[0] = '\0';
    if (info) fclose(info);
    line[strcspn(line, "\n")] = '\0';
    fprintf(stderr, "hydrofiber run: %s: stopped at the gap floor at t = %.10g: %s; outputs in %s/\n", scene_path,
            tf, line[0] ? line + 10 : "see run.txt", outdir);
    status = 3;
  } else {
    size_t pi, pj;
    char why[96] = "t_end";
    if (stop == HF_STOP_EVENT && hf_scene_stop_pair(sc, &pi, &pj) == HF_OK)
      snprintf(why, sizeof why, "stop distance reached by fibers %zu and %zu", pi + 1, pj + 1);
    else if (stop == HF_STOP_EVENT)
      snprintf(why, sizeof why, "stop distance reached");
    fprintf(stderr, "hydrofiber run: %s: reached t = %.10g (%s); outputs in %s/\n", scene_path, tf, why, outdir);
    status = 0;
  }
  hf_scene_destroy(&sc);
out:
  free(ok);
  free(ov);
  free(keybuf);
  return status;
}
