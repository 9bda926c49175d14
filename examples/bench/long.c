/* hf-bench long: the paper's long run of a scene (S1 by default) to
 * the closest end-bead distance 1.005 d with the scene's settings (the CLI's
 * defaults), against a baseline setting timed in the same process, and the
 * error of the bead positions at t = 1500 tau against a tight reference.
 * Not a test: it prints numbers (times, counts, ratios). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <hydrofiber.h>

#include "bench.h"
#include "example.h"

typedef struct lr_run {
  int status, stop;
  double t, wall, cpu;
  bench_counts cnt;
  double *x; /* final positions (3 n) */
  size_t n;
  char stepper[32], rtol[32];
} lr_run;

/* Run scene text `text` with the key/value pairs kv (NULL-terminated) to
 * t_end, stopping at end-bead distance `dend` (0: never), with output interval
 * dt_out (0: only t_end) as hydrofiber run does: with dense output (the
 * adaptive steppers' default) the outputs do not shorten the steps; fixed-step
 * steppers land on every output time. */
static int run_one(const char *text, const char *const *kv, double t_end, double dend, double dt_out, lr_run *r) {
  memset(r, 0, sizeof *r);
  r->status = HF_EINVAL;
  hf_scene *sc = NULL;
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  const char *msg = "";
  int rc = hf_scene_create(&sc);
  if (rc == HF_OK) rc = hf_scene_parse_string(sc, text, "scene");
  for (size_t i = 0; rc == HF_OK && kv && kv[i]; i += 2) rc = hf_scene_set(sc, kv[i], kv[i + 1]);
  if (rc == HF_OK) rc = hf_scene_build_system(sc, &sys);
  if (rc == HF_OK) rc = hf_scene_build_mobility(sc, &mob);
  if (rc == HF_OK) rc = hf_scene_build_stepper(sc, sys, mob, &st);
  if (rc != HF_OK) {
    hf_scene_last_error(sc, &msg);
    fprintf(stderr, "bench long: %s\n", msg);
  }
  if (rc == HF_OK) {
    hf_scene_get(sc, "stepper", r->stepper, sizeof r->stepper);
    hf_scene_get(sc, "rtol", r->rtol, sizeof r->rtol);
    rc = hf_stepper_set_stop_end_distance(st, dend);
  }
  if (rc == HF_OK) {
    double t = 0.0;
    const double w0 = ex_wall(), c0 = ex_cpu();
    rc = hf_stepper_integrate(st, &t, t_end, dt_out, NULL, NULL);
    r->wall = ex_wall() - w0;
    r->cpu = ex_cpu() - c0;
    if (rc != HF_OK) {
      hf_stepper_last_error(st, &msg);
      fprintf(stderr, "bench long: run failed: %s\n", msg);
    }
    r->t = t;
    r->stop = hf_stepper_stop_reason(st);
    bench_counts_read(st, &r->cnt);
    r->n = hf_system_num_beads(sys);
    r->x = malloc(3 * r->n * sizeof *r->x);
    if (r->x == NULL)
      rc = HF_ENOMEM;
    else
      memcpy(r->x, hf_system_positions(sys), 3 * r->n * sizeof *r->x);
  }
  r->status = rc;
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  return rc;
}

void bench_counts_read(const hf_stepper *st, bench_counts *c) {
  c->steps = hf_stepper_num_steps(st);
  c->rejected = hf_stepper_num_rejected(st);
  c->forces = hf_stepper_num_force_evals(st);
  c->mobility = hf_stepper_num_mobility_evals(st);
  c->matrices = hf_stepper_num_mobility_matrices(st);
  c->reuses = hf_stepper_num_mobility_reuses(st);
  c->jacobians = hf_stepper_num_jacobian_evals(st);
  c->solves = hf_stepper_num_linear_solves(st);
}

double bench_max_bead_distance(const double *a, const double *b, size_t nb) {
  double worst = 0.0;
  for (size_t i = 0; i < nb; i++) {
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) {
      const double q = a[3 * i + k] - b[3 * i + k];
      d2 += q * q;
    }
    worst = fmax(worst, sqrt(d2));
  }
  return worst;
}

static double max_distance(const lr_run *a, const lr_run *b) {
  if (a->x == NULL || b->x == NULL || a->n != b->n) return NAN;
  return bench_max_bead_distance(a->x, b->x, a->n);
}

static void print_row(const char *label, const lr_run *r) {
  printf("| %s | %s %g | %s | %.3f | %.2f | %.2f | %zu | %zu | %zu | %zu | %zu |\n", label, r->stepper, strtod(r->rtol, NULL),
         r->status == HF_OK ? (r->stop == HF_STOP_EVENT ? "contact" : "t_end") : hf_strerror(r->status), r->t,
         r->wall, r->cpu, r->cnt.steps, r->cnt.rejected, r->cnt.mobility, r->cnt.matrices, r->cnt.reuses);
}

static void usage(FILE *f) {
  fprintf(f,
          "usage: hf-bench long [--scene S1|S2|S3|S4] [--baseline STEPPER:RTOL] [--t-check T]\n"
          "                     [--t-end T] [--dt-out T] [--set KEY=VALUE]...\n\n"
          "Runs the scene's long run to the closest end-bead distance 1.005 d with the scene's own\n"
          "settings (the CLI defaults: what `hydrofiber run SCENE --stop-dend 1.005` does), then\n"
          "the same with the baseline stepper and tolerance (default dopri5:1e-8), and prints wall\n"
          "and CPU time, counts and their ratio. Then runs both settings to t = T_CHECK (default\n"
          "1500) and a reference (dopri5, rtol 1e-11, atol 1e-13) and prints the largest bead\n"
          "position distance from it. --dt-out is the output interval (default 10, that of the\n"
          "paper's long runs; 0: only the end): the adaptive steppers interpolate the outputs (dense\n"
          "output) and their steps do not land on them; fixed-step steppers land on every one.\n"
          "--set changes a scene key for every run (e.g. --set rtol=1e-5 to try another default).\n"
          "Run with OPENBLAS_NUM_THREADS=1 for one-core numbers.\n");
}

int bench_long(int argc, char **argv) {
  const char *scene = "S1", *baseline = "dopri5:1e-8";
  double t_check = 1500.0, t_end = 40000.0, dt_out = 10.0;
  const char *sets[32];
  size_t nsets = 0;
  char setbuf[16][256];
  for (int i = 1; i < argc; i++) {
    const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
    if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
      usage(stdout);
      return 0;
    }
    if (v == NULL) {
      usage(stderr);
      return 2;
    }
    i++;
    if (strcmp(a, "--scene") == 0)
      scene = v;
    else if (strcmp(a, "--baseline") == 0)
      baseline = v;
    else if (strcmp(a, "--t-check") == 0 || strcmp(a, "--t-end") == 0 || strcmp(a, "--dt-out") == 0) {
      char *end;
      const double x = strtod(v, &end);
      const int is_out = strcmp(a, "--dt-out") == 0;
      if (*end != '\0' || !isfinite(x) || !(x > 0.0 || (is_out && x == 0.0))) {
        fprintf(stderr, "bench long: %s needs a positive time (got '%s')\n", a, v);
        return 2;
      }
      *(is_out ? &dt_out : strcmp(a, "--t-check") == 0 ? &t_check : &t_end) = x;
    } else if (strcmp(a, "--set") == 0) {
      const char *eq = strchr(v, '=');
      if (eq == NULL || nsets / 2 >= 16 || strlen(v) >= sizeof setbuf[0]) {
        fprintf(stderr, "bench long: --set needs KEY=VALUE (got '%s')\n", v);
        return 2;
      }
      char *b = setbuf[nsets / 2];
      snprintf(b, sizeof setbuf[0], "%s", v);
      b[eq - v] = '\0';
      sets[nsets++] = b;
      sets[nsets++] = b + (eq - v) + 1;
    } else {
      usage(stderr);
      return 2;
    }
  }
  const char *text = NULL;
  for (int k = 0; k < EX_NSCENES; k++)
    if (strcmp(scene, ex_scene_names[k]) == 0) text = ex_scene_text(k);
  char bstep[32], btol[32];
  const char *colon = strchr(baseline, ':');
  if (text == NULL || colon == NULL || (size_t)(colon - baseline) >= sizeof bstep || strlen(colon + 1) >= sizeof btol) {
    fprintf(stderr, "bench long: unknown scene '%s' or baseline '%s' (want STEPPER:RTOL)\n", scene, baseline);
    return 2;
  }
  snprintf(bstep, sizeof bstep, "%.*s", (int)(colon - baseline), baseline);
  snprintf(btol, sizeof btol, "%s", colon + 1);

  /* key lists: the user's --set pairs, then the run's own */
  const char *kv_def[40], *kv_base[40], *kv_ref[40];
  size_t k = 0;
  for (; k < nsets; k++) kv_def[k] = kv_base[k] = kv_ref[k] = sets[k];
  kv_def[k] = NULL;
  const char *base_extra[] = {"stepper", bstep, "rtol", btol, NULL};
  const char *ref_extra[] = {"stepper", "dopri5", "rtol", "1e-11", "atol", "1e-13", NULL};
  for (size_t j = 0; base_extra[j]; j++) kv_base[k + j] = base_extra[j];
  kv_base[k + 4] = NULL;
  for (size_t j = 0; ref_extra[j]; j++) kv_ref[k + j] = ref_extra[j];
  kv_ref[k + 6] = NULL;

  printf("# hf-bench long (libhydrofiber %s): scene %s, long run to dend = 1.005 d (t <= %g), "
         "output interval %g tau\n\n",
         hf_version_string(), scene, t_end, dt_out);
  printf("| run | stepper rtol | stop | t (tau) | wall (s) | cpu (s) | steps | rejected | mobility evals | matrices | reuses |\n");
  printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  lr_run def, base, def_c, base_c, ref_c;
  run_one(text, kv_def, t_end, 1.005, dt_out, &def);
  print_row("default, long", &def);
  fflush(stdout);
  run_one(text, kv_base, t_end, 1.005, dt_out, &base);
  print_row("baseline, long", &base);
  fflush(stdout);
  run_one(text, kv_def, t_check, 0.0, dt_out, &def_c);
  print_row("default, check", &def_c);
  fflush(stdout);
  run_one(text, kv_base, t_check, 0.0, dt_out, &base_c);
  print_row("baseline, check", &base_c);
  fflush(stdout);
  run_one(text, kv_ref, t_check, 0.0, dt_out, &ref_c);
  print_row("reference, check", &ref_c);
  printf("\nlong run: default %.2f s CPU (%.2f s wall), baseline %.2f s CPU: ratio baseline/default %.2f (CPU), "
         "%.2f (mobility evaluations)\n",
         def.cpu, def.wall, base.cpu, def.cpu > 0 ? base.cpu / def.cpu : NAN,
         def.cnt.mobility ? (double)base.cnt.mobility / (double)def.cnt.mobility : NAN);
  printf("contact time: default %.3f tau, baseline %.3f tau, difference %.3g tau\n", def.t, base.t, def.t - base.t);
  printf("positions at t = %g: largest bead distance from the reference: default %.3g d, baseline %.3g d\n",
         t_check, max_distance(&def_c, &ref_c), max_distance(&base_c, &ref_c));
  const int ok = def.status == HF_OK && base.status == HF_OK && def_c.status == HF_OK && base_c.status == HF_OK &&
                 ref_c.status == HF_OK;
  free(def.x);
  free(base.x);
  free(def_c.x);
  free(base_c.x);
  free(ref_c.x);
  return ok ? 0 : 1;
}

int bench_long_run(const char *scene_text, const char *const *kv, double t_end, double dend, double dt_out,
                   bench_long_result *out) {
  lr_run r;
  const int rc = run_one(scene_text, kv, t_end, dend, dt_out, &r);
  out->status = rc;
  out->stop = r.stop;
  out->t = r.t;
  out->wall = r.wall;
  out->cpu = r.cpu;
  out->steps = r.cnt.steps;
  out->rejected = r.cnt.rejected;
  out->mobility = r.cnt.mobility;
  out->matrices = r.cnt.matrices;
  free(r.x);
  return rc;
}
