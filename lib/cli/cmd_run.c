/* hydrofiber run: run a scene file. Command line beats scene file beats default. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "cli.h"
#include "hydrofiber.h"

/* Options that set a scene key: option name, key. */
static const char *const option_keys[][2] = {
    {"--t-end", "t_end"},   {"--mobility", "mobility"}, {"--stepper", "stepper"},
    {"--rtol", "rtol"},     {"--atol", "atol"},         {"--dt-out", "dt_out"},
    {"--stop-dend", "stop_dend"}, {"--dt", "dt"}, {"--order", "order"}, {"--lubrication", "lubrication"},
    {"--checkpoint-every", "checkpoint_every"},
    {"--gap-floor", "gap_floor"},
    {"--pairs", "pairs"},        {"--threads", "threads"},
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
          "final.scene (the last state; continue from it into a new folder with\n"
          "'hydrofiber run DIR/final.scene --t-end T --out NEWDIR'), pairs.csv (the pair\n"
          "observables of every selected pair of fibers, see --pairs) and, with\n"
          "--trajectory, trajectory.xyz (extended XYZ). Options may come before or after\n"
          "SCENE; they override the scene file, which overrides the defaults.\n"
          "A DIR holding a previous run's files is refused (exit 2) unless --resume or\n"
          "--overwrite is given. SIGTERM/SIGINT end the run after the current step with\n"
          "run.txt (stop_reason = signal), final.scene and, with --checkpoint-every, a\n"
          "checkpoint to --resume from (exit 128 + the signal). Progress goes to stderr:\n"
          "a line every 0.5 s on a terminal, every 5 s otherwise (logs, batch jobs).\n"
          "\n"
          "  --out DIR          output directory (default: out)\n"
          "  --t-end T          end time (default %s)\n"
          "  --mobility MODEL   multipole, rp or free (default %s)\n"
          "  --order L          multipole order 1..16 (default %s)\n"
          "  --lubrication S    on or off, for the multipole model (default %s)\n"
          "  --threads N        threads of the matrix-free multipole path (default %s; the\n"
          "                     same results for any N)\n"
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
          "  --checkpoint-every T  write DIR/checkpoint (atomically) at the end of the\n"
          "                     first step after every multiple of T (default %s = never;\n"
          "                     checkpoints do not change the steps)\n"
          "  --resume           continue the run in DIR from DIR/checkpoint: give the same\n"
          "                     scene and options (t_end and --checkpoint-every may change);\n"
          "                     the outputs are as if the run had never stopped (a\n"
          "                     refused resume, e.g. another scene, changes no file)\n"
          "  --overwrite        remove the previous run's files in DIR first (only those:\n"
          "                     observables.csv, trajectory.xyz, run.txt, final.scene,\n"
          "                     checkpoint, pairs.csv, progress), then run afresh\n"
          "  --force-output     run even when the planned output exceeds 1 GB or the free\n"
          "                     space (refused otherwise, with the row count and size)\n"
          "  --progress-every S seconds between progress lines on stderr (default 0.5 on a\n"
          "                     terminal, 5 otherwise; 0: after every step)\n"
          "  --set KEY=VALUE    set any scene key (see docs/guide.md, section 5)\n"
          "\n"
          "Exit status: 0 when the run reached t_end or the stop distance; 1 for an\n"
          "invalid input (bad scene, invalid initial state: no outputs written) or a\n"
          "failed run (message on stderr, run.txt and final.scene written); 2 for a usage\n"
          "error (also: DIR holds a previous run, output too large); 3 when it stopped at\n"
          "the gap floor (the pair, its gap and the time on stderr and in run.txt;\n"
          "final.scene holds the last accepted state); 128 + N after signal N.\n",
          v[0], v[1], v[8], v[9], v[13], v[2], v[3], v[4], v[7], v[5], v[6], v[11], v[12], v[10]);
}

/* Progress of `hydrofiber run` (hf_scene_run_checked()): a line on stderr
 * every 0.5 s on a terminal (rewritten in place), every `interval` seconds
 * otherwise (logs, batch jobs), with t, steps, the stop distance and an ETA
 * that names what it assumes; once, after the first seconds, the measured
 * cost (mobility evaluations per tau, seconds per evaluation). */
typedef struct cli_run_progress {
  int tty;
  double interval, wall0, last, sample_wall;
  const char *label, *model, *stepper;
  int cost_said;
  double t_sample, dend_sample, dend_rate; /* stop-distance rate, from the previous line */
  int printed;
  size_t steps0, evals0; /* at the start (a resumed run's counts are cumulative) */
} cli_run_progress;

static void cli_run_progress_init(cli_run_progress *p, const char *label, const char *model, const char *stepper) {
  memset(p, 0, sizeof *p);
  p->tty = isatty(STDERR_FILENO);
  p->interval = p->tty ? 0.5 : 5.0;
  p->wall0 = cli_wall_now();
  p->last = p->wall0;
  p->label = label;
  p->model = model;
  p->stepper = stepper;
  p->t_sample = NAN;
}

/* Wall seconds as text: "42 s", "7.5 min", "3.2 h", "2.1 days". */
static void say_seconds(char *buf, size_t len, double s) {
  if (!isfinite(s) || s < 0.0)
    snprintf(buf, len, "unknown");
  else if (s < 120.0)
    snprintf(buf, len, "%.0f s", s);
  else if (s < 7200.0)
    snprintf(buf, len, "%.1f min", s / 60.0);
  else if (s < 172800.0)
    snprintf(buf, len, "%.1f h", s / 3600.0);
  else
    snprintf(buf, len, "%.1f days", s / 86400.0);
}

/* The time the run will end at, and what that assumes. */
static double planned_end(const cli_run_progress *p, const hf_run_status *s, const char **why) {
  *why = "assuming the run goes to t_end";
  if (s->stop_dend > 0.0 && isfinite(s->dend) && p->dend_rate > 0.0) {
    const double te = s->t + (s->dend - s->stop_dend) / p->dend_rate;
    if (te < s->t_end) {
      *why = "to the stop distance, its approach extrapolated linearly";
      return te;
    }
  }
  if (s->stop_dend > 0.0) *why = "assuming the run goes to t_end: the stop distance is not being approached";
  return s->t_end;
}

static int cli_run_progress_cb(const hf_run_status *s, void *ud) {
  cli_run_progress *p = ud;
  const double now = cli_wall_now(), el = now - p->wall0;
  if (s->t == s->t_start && p->steps0 == 0 && p->evals0 == 0 && !p->printed) {
    p->steps0 = s->steps;
    p->evals0 = s->mobility_evals;
    if (s->beads > 100 && strcmp(p->model, "multipole") == 0)
      fprintf(stderr,
              "hydrofiber run: %s: %zu beads under the multipole model: one mobility evaluation costs about "
              "N^3 (seconds at 100 beads, minutes at 300); the measured cost follows after the first steps\n",
              p->label, s->beads);
    return 0;
  }
  if (now - p->last < p->interval) return 0;
  p->last = now;
  const double span = s->t - s->t_start;
  /* the stop distance's rate of approach since the previous line */
  if (isfinite(p->t_sample) && s->t > p->t_sample && isfinite(s->dend))
    p->dend_rate = (p->dend_sample - s->dend) / (s->t - p->t_sample);
  p->t_sample = s->t;
  p->dend_sample = s->dend;
  char eta[160] = "ETA not known yet", tmp[32];
  const size_t steps = s->steps - p->steps0, evals = s->mobility_evals - p->evals0;
  const int known = span > 0.0 && steps >= 3 && el >= 1.0;
  double t_stop = s->t_end;
  if (known) {
    const char *why;
    t_stop = planned_end(p, s, &why);
    say_seconds(tmp, sizeof tmp, (t_stop - s->t) * el / span);
    snprintf(eta, sizeof eta, "ETA %s (%s)", tmp, why);
  }
  char dend[96] = "";
  if (s->stop_dend > 0.0) snprintf(dend, sizeof dend, ", dend %.6g (stops at %.6g)", s->dend, s->stop_dend);
  fprintf(stderr, "%s%s: t = %.6g / %.6g, %zu steps%s, elapsed %.1f s, %s%s", p->tty ? "\r" : "", p->label, s->t,
          s->t_end, s->steps, dend, el, eta, p->tty ? "   " : "\n");
  p->printed = 1;
  if (!p->cost_said && known && el >= 2.0 && evals > 0) {
    /* the run's own cost, measured over its first steps */
    p->cost_said = 1;
    const double per_tau = (double)evals / span, per_eval = el / (double)evals;
    say_seconds(tmp, sizeof tmp, (t_stop - s->t) * el / span);
    fprintf(stderr,
            "%scost: %zu beads, mobility %s, stepper %s: %.3g mobility evaluations per tau, %.3g s each "
            "(measured over the first %zu steps); about %s more at this rate\n",
            p->tty ? "\n" : "", s->beads, p->model, p->stepper, per_tau, per_eval, steps, tmp);
  }
  fflush(stderr);
  return 0;
}

static void cli_run_progress_done(cli_run_progress *p) {
  if (p->tty && p->printed) fprintf(stderr, "\n");
}

/* The signal that asked the run to stop (0: none). The one piece of global
 * state of `hydrofiber run`: a signal handler can only reach a global. */
static volatile sig_atomic_t stop_signal = 0;

static void on_signal(int sig) { stop_signal = sig; }

/* SIGINT and SIGTERM set stop_signal (once: a second one ends the process). */
static void catch_signals(struct sigaction old[2]) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESETHAND;
  sigaction(SIGINT, &sa, &old[0]);
  sigaction(SIGTERM, &sa, &old[1]);
}

static void restore_signals(const struct sigaction old[2]) {
  sigaction(SIGINT, &old[0], NULL);
  sigaction(SIGTERM, &old[1], NULL);
}

/* The message of a gap-floor stop, from run.txt. */
static void gap_message(const char *outdir, char *line, size_t len) {
  char path[4096];
  snprintf(path, sizeof path, "%s/run.txt", outdir);
  FILE *info = fopen(path, "r");
  line[0] = '\0';
  while (info && fgets(line, (int)len, info) && strncmp(line, "message = surface gap", 21) != 0) line[0] = '\0';
  if (info) fclose(info);
  line[strcspn(line, "\n")] = '\0';
}

/* Run the scene with the policy, report on stderr; the exit status. */
static int run_and_report(hf_scene *sc, const char *scene_path, const char *outdir, int policy,
                          double progress_every) {
  char model[64] = "?", stepper[64] = "?", t_start[64] = "0", t_end[64] = "0";
  hf_scene_get(sc, "mobility", model, sizeof model);
  hf_scene_get(sc, "stepper", stepper, sizeof stepper);
  hf_scene_get(sc, "t_start", t_start, sizeof t_start);
  hf_scene_get(sc, "t_end", t_end, sizeof t_end);
  const int resume = (policy & 3) == HF_OUTPUT_RESUME;
  if (!resume && strcmp(t_start, t_end) == 0 && atof(t_start) > 0.0) {
    /* final.scene of a finished run: its t_end is where it stopped */
    fprintf(stderr,
            "hydrofiber run: %s: t_end = t_start = %s: nothing to integrate; to continue from this state give "
            "--t-end T (later than %s) and a new --out DIR\n",
            scene_path, t_start, t_start);
    return 2;
  }
  /* the paper's values a scene leaves out still run in 0.x, but not silently */
  char w[256];
  for (size_t i = 0; hf_scene_warning(sc, i, w, sizeof w) == HF_OK; i++)
    fprintf(stderr, "hydrofiber run: %s: warning: %s\n", scene_path, w);
  cli_run_progress prog;
  cli_run_progress_init(&prog, scene_path, model, stepper);
  if (progress_every >= 0.0) prog.interval = progress_every;
  struct sigaction old[2];
  stop_signal = 0;
  catch_signals(old);
  double tf = 0.0;
  int stop = 0;
  const int rc = hf_scene_run_checked(sc, outdir, policy, &stop_signal, cli_run_progress_cb, &prog, &tf, &stop);
  restore_signals(old);
  cli_run_progress_done(&prog);
  const char *msg;
  hf_scene_last_error(sc, &msg);
  if (rc == HF_EEXIST) {
    fprintf(stderr, "hydrofiber run: %s\nhydrofiber run: give --resume to continue it (from DIR/checkpoint) or "
                    "--overwrite to replace those files, or choose another --out\n", msg);
    return 2;
  }
  if (rc == HF_ENOSPC) {
    fprintf(stderr, "hydrofiber run: %s (--force-output)\n", msg);
    return 2;
  }
  if (rc != HF_OK) {
    fprintf(stderr, "hydrofiber run: %s\n", msg);
    return 1;
  }
  if (stop == HF_STOP_CALLBACK && stop_signal) {
    char ck[4200];
    snprintf(ck, sizeof ck, "%s/checkpoint", outdir);
    FILE *f = fopen(ck, "rb");
    if (f) fclose(f);
    fprintf(stderr, "hydrofiber run: %s: stopped by signal %d at t = %.10g; run.txt, final.scene%s in %s/%s\n",
            scene_path, (int)stop_signal, tf, f ? " and checkpoint" : "", outdir,
            f ? " (continue with the same command and --resume)" : "");
    return 128 + (int)stop_signal;
  }
  if (stop == HF_STOP_GAP_FLOOR) {
    /* the message naming the pair is the record's (run.txt) */
    char line[1024];
    gap_message(outdir, line, sizeof line);
    fprintf(stderr, "hydrofiber run: %s: stopped at the gap floor at t = %.10g: %s; outputs in %s/\n", scene_path,
            tf, line[0] ? line + 10 : "see run.txt", outdir);
    return 3;
  }
  size_t pi, pj;
  char why[96] = "t_end";
  if (stop == HF_STOP_EVENT && hf_scene_stop_pair(sc, &pi, &pj) == HF_OK)
    snprintf(why, sizeof why, "stop distance reached by fibers %zu and %zu", pi + 1, pj + 1);
  else if (stop == HF_STOP_EVENT)
    snprintf(why, sizeof why, "stop distance reached");
  fprintf(stderr, "hydrofiber run: %s: reached t = %.10g (%s); outputs in %s/\n", scene_path, tf, why, outdir);
  return 0;
}

int cmd_run(int argc, char **argv) {
  const char *scene_path = NULL, *outdir = "out";
  /* collect overrides first: they are applied after the scene file is read */
  const char **ok = calloc((size_t)argc + 1, sizeof *ok), **ov = calloc((size_t)argc + 1, sizeof *ov);
  char(*keybuf)[64] = calloc((size_t)argc + 1, sizeof *keybuf);
  size_t nov = 0;
  int status = 2, resume = 0, overwrite = 0, force_output = 0;
  double progress_every = -1.0; /* < 0: 0.5 s on a terminal, 5 s otherwise */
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
    if (strcmp(a, "--overwrite") == 0) {
      overwrite = 1;
      continue;
    }
    if (strcmp(a, "--force-output") == 0) {
      force_output = 1;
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
    if (strcmp(name, "--progress-every") == 0) {
      if (!cli_real("--progress-every", val, &progress_every) || progress_every < 0.0) {
        fprintf(stderr, "hydrofiber run: --progress-every needs seconds >= 0, got '%s'\n", val);
        goto out;
      }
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
  if (resume && overwrite) {
    fprintf(stderr, "hydrofiber run: --resume and --overwrite exclude each other\n");
    hf_scene_destroy(&sc);
    goto out;
  }
  status = run_and_report(sc, scene_path, outdir,
                          (resume ? HF_OUTPUT_RESUME : overwrite ? HF_OUTPUT_OVERWRITE : HF_OUTPUT_REFUSE) |
                              (force_output ? HF_OUTPUT_ALLOW_LARGE : 0),
                          progress_every);
  hf_scene_destroy(&sc);
out:
  free(ok);
  free(ov);
  free(keybuf);
  return status;
}
