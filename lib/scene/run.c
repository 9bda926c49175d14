/* Running a scene: output files (observables.csv, trajectory.xyz, run.txt, final.scene). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>

#include "hydrofiber/observables.h"
#include "hydrofiber/version.h"
#include "internal/scene_impl.h"
#include "internal/system_impl.h"

typedef struct run_ctx {
  hf_scene *sc;
  FILE *csv, *xyz;
  hf_progress_fn progress;
  void *user_data;
  double t_end;
  int io_error;
} run_ctx;

static double deg(double rad) { return rad * 180.0 / HF_PI; }

static void put(FILE *f, double v, int ok) {
  if (ok && isfinite(v))
    fprintf(f, ",%.12g", v);
  else
    fputs(",nan", f);
}

static void write_header(FILE *f, size_t nf) {
  fputs("t", f);
  for (size_t i = 1; i <= nf; i++) fprintf(f, ",xc%zu,yc%zu,zc%zu", i, i, i);
  for (size_t i = 1; i <= nf; i++) fprintf(f, ",theta%zu,phi%zu", i, i);
  for (size_t i = 1; i <= nf; i++) fprintf(f, ",thetat%zu", i);
  if (nf == 2) fputs(",dH,dZ,dtheta,dend,res_parallel,res_horizontal,res_perpendicular,res_level", f);
  fputc('\n', f);
}

static void write_row(FILE *f, const hf_system *sys, double t) {
  const size_t nf = hf_system_num_fibers(sys);
  fprintf(f, "%.12g", t);
  for (size_t i = 0; i < nf; i++) {
    double c[3];
    hf_fiber_centre(sys, i, c);
    put(f, c[0], 1);
    put(f, c[1], 1);
    put(f, c[2], 1);
  }
  for (size_t i = 0; i < nf; i++) {
    double th = 0, ph = 0;
    int ok = hf_fiber_angles(sys, i, &th, &ph) == HF_OK;
    put(f, deg(th), ok);
    put(f, deg(ph), ok);
  }
  for (size_t i = 0; i < nf; i++) {
    double tt = 0;
    int ok = hf_fiber_theta_tilde(sys, i, &tt) == HF_OK;
    put(f, deg(tt), ok);
  }
  if (nf == 2) {
    double dH = 0, dZ = 0, dth = 0, dend = 0, r[4] = {0};
    int ok = hf_pair_separation(sys, 0, 1, &dH, &dZ, NULL) == HF_OK;
    put(f, dH, ok);
    put(f, dZ, ok);
    ok = hf_pair_separation(sys, 0, 1, NULL, NULL, &dth) == HF_OK;
    put(f, deg(dth), ok);
    ok = hf_pair_end_distance(sys, 0, 1, &dend) == HF_OK;
    put(f, dend, ok);
    ok = hf_pair_aligned_residuals(sys, 0, 1, r) == HF_OK;
    for (int k = 0; k < 4; k++) put(f, r[k], ok);
  }
  fputc('\n', f);
}

static void write_frame(FILE *f, const hf_system *sys, double t) {
  const size_t n = hf_system_num_beads(sys);
  const double *x = hf_system_positions(sys);
  fprintf(f, "%zu\nTime=%.12g Properties=species:S:1:pos:R:3:fiber:I:1:radius:R:1\n", n, t);
  for (size_t k = 0; k < hf_system_num_fibers(sys); k++) {
    size_t first, count;
    hf_system_fiber_range(sys, k, &first, &count);
    for (size_t b = first; b < first + count; b++)
      fprintf(f, "B %.12g %.12g %.12g %zu %.6g\n", x[3 * b], x[3 * b + 1], x[3 * b + 2], k + 1,
              hf_system_radius(sys));
  }
}

static int observe(const hf_system *sys, double t, size_t k, void *ud) {
  (void)k;
  run_ctx *rc = ud;
  write_row(rc->csv, sys, t);
  if (rc->xyz) write_frame(rc->xyz, sys, t);
  if (ferror(rc->csv) || (rc->xyz && ferror(rc->xyz))) {
    rc->io_error = 1;
    return -1;
  }
  if (rc->progress && rc->progress(t, rc->t_end, rc->user_data) != 0) return -2;
  return 0;
}

static int make_dir(const char *dir) {
  if (mkdir(dir, 0777) == 0 || errno == EEXIST) {
    struct stat st;
    if (stat(dir, &st) == 0 && S_ISDIR(st.st_mode)) return 0;
  }
  return -1;
}

static FILE *open_in(const char *dir, const char *name, char *path, size_t len) {
  snprintf(path, len, "%s/%s", dir, name);
  return fopen(path, "w");
}

/* final.scene: the scene with the system's current beads and time. */
static int write_final(hf_scene *sc, const hf_system *sys, double t, const char *path) {
  hf_scene *fin;
  if (hf_scene_create(&fin) != HF_OK) return HF_ENOMEM;
  fin->p = sc->p;
  fin->p.t_start = t;
  if (sc->p.delta <= 0.0) fin->p.delta = hf__scene_delta(sc); /* keep the window explicit */
  int rc = HF_OK;
  const double *x = hf_system_positions(sys);
  for (size_t k = 0; k < hf_system_num_fibers(sys) && rc == HF_OK; k++) {
    size_t first, count;
    hf_system_fiber_range(sys, k, &first, &count);
    char *text = malloc(32 + count * 80);
    if (text == NULL) {
      rc = HF_ENOMEM;
      break;
    }
    size_t off = (size_t)sprintf(text, "beads %zu\n", count);
    for (size_t b = first; b < first + count; b++)
      off += (size_t)sprintf(text + off, "%.17g %.17g %.17g\n", x[3 * b], x[3 * b + 1], x[3 * b + 2]);
    rc = hf_scene_parse_string(fin, text, "final");
    free(text);
  }
  if (rc == HF_OK) rc = hf_scene_write_file(fin, path);
  hf_scene_destroy(&fin);
  return rc;
}

int hf_scene_run(hf_scene *sc, const char *outdir, hf_progress_fn progress, void *user_data,
                 double *t_final, int *stop) {
  if (sc == NULL) return HF_EINVAL;
  if (outdir == NULL) return hf__fail(&sc->err, HF_EINVAL, "output directory is NULL");
  if (!(sc->p.t_end >= sc->p.t_start))
    return hf__fail(&sc->err, HF_EINVAL, "t_end (%g) is before t_start (%g)", sc->p.t_end, sc->p.t_start);
  if (make_dir(outdir) != 0)
    return hf__fail(&sc->err, HF_EIO, "cannot create output directory '%s': %s", outdir, strerror(errno));
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  run_ctx ctx = {sc, NULL, NULL, progress, user_data, sc->p.t_end, 0};
  char path[4096];
  int rc;
  if ((rc = hf_scene_build_system(sc, &sys)) || (rc = hf_scene_build_mobility(sc, &mob)) ||
      (rc = hf_scene_build_stepper(sc, sys, mob, &st)))
    goto done;
  ctx.csv = open_in(outdir, "observables.csv", path, sizeof path);
  if (ctx.csv == NULL) {
    rc = hf__fail(&sc->err, HF_EIO, "cannot write %s: %s", path, strerror(errno));
    goto done;
  }
  /* whole rows only: a run killed from outside keeps every row it wrote */
  setvbuf(ctx.csv, NULL, _IOLBF, 0);
  write_header(ctx.csv, hf_system_num_fibers(sys));
  if (sc->p.trajectory) {
    ctx.xyz = open_in(outdir, "trajectory.xyz", path, sizeof path);
    if (ctx.xyz == NULL) {
      rc = hf__fail(&sc->err, HF_EIO, "cannot write %s: %s", path, strerror(errno));
      goto done;
    }
  }
  double t = sc->p.t_start;
  const clock_t c0 = clock();
  rc = hf_stepper_integrate(st, &t, sc->p.t_end, sc->p.dt_out, observe, &ctx);
  const double cpu = (double)(clock() - c0) / CLOCKS_PER_SEC;
  if (rc != HF_OK) {
    const char *m;
    hf_stepper_last_error(st, &m);
    if (ctx.io_error)
      rc = hf__fail(&sc->err, HF_EIO, "write error in %s", outdir);
    else
      rc = hf__fail(&sc->err, rc, "run stopped at t = %.12g: %s", t, m);
  }
  if (t_final) *t_final = t;
  if (stop) *stop = hf_stepper_stop_reason(st);
  /* run.txt and final.scene are written whatever happened, for the record and to resume */
  FILE *info = open_in(outdir, "run.txt", path, sizeof path);
  if (info != NULL) {
    static const char *const reasons[] = {"failed", "t_end", "stop_dend", "observer"};
    const int r = hf_stepper_stop_reason(st);
    fprintf(info, "# hydrofiber %s run record\n", hf_version_string());
    fprintf(info, "library_version = %s\n", hf_version_string());
    hf__scene_write_keys(sc, info);
    fprintf(info, "delta_resolved = %.17g\n", hf__scene_delta(sc));
    fprintf(info, "mobility_model = %s\nstepper_name = %s\nstepper_order = %d\n", hf_mobility_name(mob),
            hf_stepper_name(st), hf_stepper_order(st));
    if (hf_mobility_order(mob) > 0)
      fprintf(info, "multipole_order = %d\nlubrication_on = %d\nlubrication_cutoff_radii = %.6g\n",
              hf_mobility_order(mob), hf_mobility_lubrication(mob), hf_mobility_lubrication_cutoff(mob));
    fprintf(info, "fibers = %zu\nbeads = %zu\n", hf_system_num_fibers(sys), hf_system_num_beads(sys));
    fprintf(info, "status = %d (%s)\nstop_reason = %s\nt_final = %.17g\n", rc, hf_strerror(rc),
            reasons[r >= 0 && r <= 3 ? r : 0], t);
    if (rc != HF_OK) fprintf(info, "message = %s\n", sc->err.msg);
    fprintf(info,
            "steps = %zu\nrejected = %zu\nforce_evals = %zu\nmobility_evals = %zu\nmobility_matrices = %zu\n"
            "mobility_reuses = %zu\njacobian_evals = %zu\nlinear_solves = %zu\ncpu_seconds = %.3f\n",
            hf_stepper_num_steps(st), hf_stepper_num_rejected(st), hf_stepper_num_force_evals(st),
            hf_stepper_num_mobility_evals(st), hf_stepper_num_mobility_matrices(st), hf_stepper_num_mobility_reuses(st),
            hf_stepper_num_jacobian_evals(st), hf_stepper_num_linear_solves(st), cpu);
    if (fclose(info) != 0 && rc == HF_OK) rc = hf__fail(&sc->err, HF_EIO, "write error in run.txt");
  } else if (rc == HF_OK) {
    rc = hf__fail(&sc->err, HF_EIO, "cannot write %s", path);
  }
  snprintf(path, sizeof path, "%s/final.scene", outdir);
  int frc = write_final(sc, sys, t, path);
  if (frc != HF_OK && rc == HF_OK) rc = hf__fail(&sc->err, frc, "cannot write %s", path);
done:
  if (ctx.csv && fclose(ctx.csv) != 0 && rc == HF_OK) rc = hf__fail(&sc->err, HF_EIO, "write error in observables.csv");
  if (ctx.xyz && fclose(ctx.xyz) != 0 && rc == HF_OK) rc = hf__fail(&sc->err, HF_EIO, "write error in trajectory.xyz");
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return rc;
}
