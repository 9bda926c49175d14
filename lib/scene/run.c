/* Running a scene: output files (observables.csv, trajectory.xyz, run.txt, final.scene). */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include "hydrofiber/observables.h"
#include "hydrofiber/version.h"
#include "internal/scene_impl.h"
#include "internal/stepper_impl.h"
#include "internal/system_impl.h"

/* The scene's section of DIR/checkpoint (after the stepper state): what a
 * resumed run needs to continue the output files where the checkpoint was. */
#define CK_SCENE_MAGIC "HFSCENE1"
#define CK_SCENE_SIZE 48
typedef struct ck_scene {
  uint64_t fingerprint;  /* hf__scene_fingerprint() of the run */
  int64_t csv_len;       /* bytes of observables.csv at the checkpoint */
  int64_t xyz_len;       /* bytes of trajectory.xyz, -1 when not written */
  double cpu_seconds;    /* CPU time of the run up to the checkpoint */
} ck_scene;

typedef struct run_ctx {
  hf_scene *sc;
  FILE *csv, *xyz;
  hf_progress_fn progress;
  void *user_data;
  double t_end;
  int io_error;
  /* checkpoints: every ck_every, at the first output time >= ck_next */
  hf_stepper *st;
  const char *ck_path;
  double ck_every, ck_next, dt_out;
  double ck_land; /* the output time of the next checkpoint, where steps land */
  int ck_error;
  int ck_status;
  char ck_msg[HF_ERRMSG_LEN];
  uint64_t fingerprint;
  double cpu_before; /* CPU seconds of the run before this process (resume) */
  clock_t c0;
  /* resume: the row at the checkpoint time is in the files already, and the
   * driver observes its starting time */
  int skip_first;
  double skip_t;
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

static double ck_next_after(const run_ctx *rc, double t) {
  /* the slack keeps k dt_out that rounds just below m T from waiting a row */
  return (floor((t + 1e-9 * rc->dt_out) / rc->ck_every) + 1.0) * rc->ck_every;
}

/* The next checkpoint's output time (the first k dt_out with k dt_out + slack >=
 * ck_next), made the end of a step: with dense output the state there is then
 * the integrator's own, not an interpolation. */
static void plan_checkpoint(run_ctx *rc, double t) {
  rc->ck_next = ck_next_after(rc, t);
  const double kk = ceil(rc->ck_next / rc->dt_out - 1e-9);
  rc->ck_land = kk * rc->dt_out;
  hf__stepper_set_landing(rc->st, rc->ck_land);
}

/* Flush and sync a file, and give its length (what the checkpoint records). */
static int sync_len(FILE *f, int64_t *len) {
  if (fflush(f) != 0 || fsync(fileno(f)) != 0) return -1;
  const off_t pos = ftello(f);
  if (pos < 0) return -1;
  *len = (int64_t)pos;
  return 0;
}

static int write_checkpoint(run_ctx *rc, double t) {
  ck_scene ck = {rc->fingerprint, 0, -1, rc->cpu_before + (double)(clock() - rc->c0) / CLOCKS_PER_SEC};
  if (sync_len(rc->csv, &ck.csv_len) != 0 || (rc->xyz && sync_len(rc->xyz, &ck.xyz_len) != 0)) {
    rc->io_error = 1;
    return -1;
  }
  unsigned char buf[CK_SCENE_SIZE];
  memcpy(buf, CK_SCENE_MAGIC, 8);
  memcpy(buf + 8, &ck.fingerprint, 8);
  memcpy(buf + 16, &ck.csv_len, 8);
  memcpy(buf + 24, &ck.xyz_len, 8);
  memcpy(buf + 32, &ck.cpu_seconds, 8);
  memcpy(buf + 40, &rc->ck_every, 8);
  rc->ck_status = hf__stepper_checkpoint_save(rc->st, t, rc->ck_path, buf, sizeof buf);
  if (rc->ck_status != HF_OK) {
    /* the driver's "observer asked to stop" replaces the stepper's message */
    memcpy(rc->ck_msg, rc->st->err.msg, sizeof rc->ck_msg);
    rc->ck_error = 1;
    return -1;
  }
  plan_checkpoint(rc, t);
  return 0;
}

static int observe(const hf_system *sys, double t, size_t k, void *ud) {
  run_ctx *rc = ud;
  if (rc->skip_first) {
    rc->skip_first = 0;
    if (t == rc->skip_t) return 0;
  }
  write_row(rc->csv, sys, t);
  if (rc->xyz) write_frame(rc->xyz, sys, t);
  if (ferror(rc->csv) || (rc->xyz && ferror(rc->xyz))) {
    rc->io_error = 1;
    return -1;
  }
  /* regular output times only (the driver lands on k dt_out exactly), so that
   * a resumed driver observes its start as the uninterrupted one did */
  if (rc->ck_every > 0.0 && t == (double)k * rc->dt_out && t + 1e-9 * rc->dt_out >= rc->ck_next &&
      t == rc->ck_land && write_checkpoint(rc, t) != 0)
    return -1;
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

/* Reopen an output file of the interrupted run, cut back to the length the
 * checkpoint recorded (rows written after it are written again). */
static FILE *reopen_at(hf_scene *sc, const char *dir, const char *name, int64_t len, int *rc) {
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", dir, name);
  FILE *f = fopen(path, "r+");
  if (f == NULL) {
    *rc = hf__fail(&sc->err, HF_EIO, "cannot resume: cannot open %s: %s", path, strerror(errno));
    return NULL;
  }
  struct stat sb;
  if (fstat(fileno(f), &sb) != 0 || (int64_t)sb.st_size < len) {
    *rc = hf__fail(&sc->err, HF_EIO, "cannot resume: %s has %lld bytes, fewer than the %lld the checkpoint records",
                   path, (long long)sb.st_size, (long long)len);
    fclose(f);
    return NULL;
  }
  if (ftruncate(fileno(f), (off_t)len) != 0 || fseeko(f, 0, SEEK_END) != 0) {
    *rc = hf__fail(&sc->err, HF_EIO, "cannot resume: cannot truncate %s: %s", path, strerror(errno));
    fclose(f);
    return NULL;
  }
  *rc = HF_OK;
  return f;
}

/* Load DIR/checkpoint into st and reopen the output files where it was written. */
static int resume_from(run_ctx *ctx, hf_scene *sc, hf_stepper *st, const char *outdir, double *t) {
  void *extra = NULL;
  size_t ne = 0;
  int rc = hf__stepper_checkpoint_load(st, t, ctx->ck_path, &extra, &ne);
  if (rc != HF_OK) {
    const char *m;
    hf_stepper_last_error(st, &m);
    return hf__fail(&sc->err, rc, "cannot resume: %s", m);
  }
  if (ne != CK_SCENE_SIZE || memcmp(extra, CK_SCENE_MAGIC, 8) != 0) {
    free(extra);
    return hf__fail(&sc->err, HF_EPARSE, "cannot resume: %s was not written by a scene run", ctx->ck_path);
  }
  ck_scene ck;
  const unsigned char *b = extra;
  memcpy(&ck.fingerprint, b + 8, 8);
  memcpy(&ck.csv_len, b + 16, 8);
  memcpy(&ck.xyz_len, b + 24, 8);
  memcpy(&ck.cpu_seconds, b + 32, 8);
  free(extra);
  if (ck.fingerprint != ctx->fingerprint)
    return hf__fail(&sc->err, HF_EINVAL,
                    "cannot resume: %s was written by a run of another scene or with other settings "
                    "(only t_end and checkpoint_every may change)", ctx->ck_path);
  if (!(sc->p.t_end >= *t))
    return hf__fail(&sc->err, HF_EINVAL, "cannot resume: t_end (%.17g) is before the checkpoint time %.17g",
                    sc->p.t_end, *t);
  if (ck.csv_len < 0 || (sc->p.trajectory && ck.xyz_len < 0) || !isfinite(ck.cpu_seconds))
    return hf__fail(&sc->err, HF_EPARSE, "cannot resume: %s records invalid file lengths", ctx->ck_path);
  ctx->cpu_before = ck.cpu_seconds;
  if ((ctx->csv = reopen_at(sc, outdir, "observables.csv", ck.csv_len, &rc)) == NULL) return rc;
  if (sc->p.trajectory && (ctx->xyz = reopen_at(sc, outdir, "trajectory.xyz", ck.xyz_len, &rc)) == NULL) return rc;
  ctx->skip_first = 1;
  ctx->skip_t = *t;
  return HF_OK;
}

static int run_scene(hf_scene *sc, const char *outdir, hf_progress_fn progress, void *user_data,
                     double *t_final, int *stop, int resume) {
  if (sc == NULL) return HF_EINVAL;
  if (outdir == NULL) return hf__fail(&sc->err, HF_EINVAL, "output directory is NULL");
  if (!(sc->p.t_end >= sc->p.t_start))
    return hf__fail(&sc->err, HF_EINVAL, "t_end (%g) is before t_start (%g)", sc->p.t_end, sc->p.t_start);
  if (make_dir(outdir) != 0)
    return hf__fail(&sc->err, HF_EIO, "cannot create output directory '%s': %s", outdir, strerror(errno));
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  run_ctx ctx = {.sc = sc, .progress = progress, .user_data = user_data, .t_end = sc->p.t_end};
  char path[4096], ck_path[4096];
  snprintf(ck_path, sizeof ck_path, "%s/checkpoint", outdir);
  ctx.ck_path = ck_path;
  ctx.ck_every = sc->p.checkpoint_every;
  ctx.dt_out = sc->p.dt_out;
  ctx.fingerprint = hf__scene_fingerprint(sc);
  double t = sc->p.t_start;
  int rc;
  if ((rc = hf_scene_build_system(sc, &sys)) || (rc = hf_scene_build_mobility(sc, &mob)) ||
      (rc = hf_scene_build_stepper(sc, sys, mob, &st)))
    goto done;
  ctx.st = st;
  if (resume) {
    if ((rc = resume_from(&ctx, sc, st, outdir, &t)) != HF_OK) goto done;
    setvbuf(ctx.csv, NULL, _IOLBF, 0);
    goto integrate;
  }
  /* a checkpoint of an earlier run in outdir no longer matches its files */
  remove(ck_path);
  snprintf(path, sizeof path, "%s/checkpoint.tmp", outdir);
  remove(path);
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
integrate:
  if (ctx.ck_every > 0.0 && ctx.dt_out > 0.0) plan_checkpoint(&ctx, t);
  ctx.c0 = clock();
  rc = hf_stepper_integrate(st, &t, sc->p.t_end, sc->p.dt_out, observe, &ctx);
  /* cumulative over the resumed runs (the time lost after the last checkpoint is not counted) */
  const double cpu = ctx.cpu_before + (double)(clock() - ctx.c0) / CLOCKS_PER_SEC;
  if (rc != HF_OK) {
    const char *m;
    hf_stepper_last_error(st, &m);
    if (ctx.ck_error)
      rc = hf__fail(&sc->err, ctx.ck_status, "checkpoint at t = %.12g failed: %s", t, ctx.ck_msg);
    else if (ctx.io_error)
      rc = hf__fail(&sc->err, HF_EIO, "write error in %s", outdir);
    else
      rc = hf__fail(&sc->err, rc, "run stopped at t = %.12g: %s", t, m);
  }
  if (t_final) *t_final = t;
  if (stop) *stop = hf_stepper_stop_reason(st);
  /* run.txt and final.scene are written whatever happened, for the record and to resume */
  FILE *info = open_in(outdir, "run.txt", path, sizeof path);
  if (info != NULL) {
    static const char *const reasons[] = {"failed", "t_end", "stop_dend", "observer", "gap_floor"};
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
    if (hf_mobility_lubrication(mob))
      fprintf(info, "lubrication_achieved_tolerance = %.3g\n", hf_mobility_lubrication_achieved_tolerance(mob));
    fprintf(info, "fibers = %zu\nbeads = %zu\n", hf_system_num_fibers(sys), hf_system_num_beads(sys));
    fprintf(info, "status = %d (%s)\nstop_reason = %s\nt_final = %.17g\n", rc, hf_strerror(rc),
            reasons[r >= 0 && r <= 4 ? r : 0], t);
    if (rc != HF_OK) fprintf(info, "message = %s\n", sc->err.msg);
    size_t gi, gj;
    double gap, gt;
    const char *gmsg;
    if (hf_stepper_gap_stop(st, &gi, &gj, &gap, &gt, &gmsg) == HF_OK)
      fprintf(info, "gap_pair = %zu %zu\ngap = %.17g\nmessage = %s\n", gi, gj, gap, gmsg);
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

int hf_scene_run(hf_scene *sc, const char *outdir, hf_progress_fn progress, void *user_data,
                 double *t_final, int *stop) {
  return run_scene(sc, outdir, progress, user_data, t_final, stop, 0);
}

int hf_scene_resume(hf_scene *sc, const char *outdir, hf_progress_fn progress, void *user_data,
                    double *t_final, int *stop) {
  return run_scene(sc, outdir, progress, user_data, t_final, stop, 1);
}
