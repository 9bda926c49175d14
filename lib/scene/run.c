/* Running a scene: output files (observables.csv, trajectory.xyz, run.txt, final.scene). */
#include <errno.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/statvfs.h>
#include <sys/types.h>
#include <time.h>
#include <unistd.h>

#include "hydrofiber/observables.h"
#include "hydrofiber/version.h"
#include "internal/scene_impl.h"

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
  const hf_system *sys;
  FILE *csv, *xyz;
  FILE *pairs_csv;    /* pairs.csv, NULL when no pair is selected */
  size_t *pairs, np;  /* the selected pairs (fibers from 0), 2 a pair */
  hf_progress_fn progress;          /* hf_scene_run(): at output times */
  hf_run_progress_fn step_progress; /* hf_scene_run_checked(): after every step */
  void *user_data;
  const volatile sig_atomic_t *interrupt;
  int interrupted;  /* the value of *interrupt that stopped the run (0: none) */
  hf_run_status status;
  double t_end;
  int io_error;
  /* checkpoints: at the end of the first step at or after every multiple of ck_every */
  hf_stepper *st;
  const char *ck_path;
  double ck_every, ck_next, dt_out;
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

/* The pair columns dH,dZ,dtheta,dend,res_* of fibers i, j (observables.csv and pairs.csv). */
static void put_pair(FILE *f, const hf_system *sys, size_t i, size_t j) {
  double dH = 0, dZ = 0, dth = 0, dend = 0, r[4] = {0};
  int ok = hf_pair_separation(sys, i, j, &dH, &dZ, NULL) == HF_OK;
  put(f, dH, ok);
  put(f, dZ, ok);
  ok = hf_pair_separation(sys, i, j, NULL, NULL, &dth) == HF_OK;
  put(f, deg(dth), ok);
  ok = hf_pair_end_distance(sys, i, j, &dend) == HF_OK;
  put(f, dend, ok);
  ok = hf_pair_aligned_residuals(sys, i, j, r) == HF_OK;
  for (int k = 0; k < 4; k++) put(f, r[k], ok);
}

#define PAIRS_HEADER "t,i,j,dH,dZ,dtheta,dend,res_parallel,res_horizontal,res_perpendicular,res_level\n"

/* pairs.csv: one row per selected pair, fibers numbered from 1. */
static void write_pair_rows(FILE *f, const hf_system *sys, double t, const size_t *pairs, size_t np) {
  for (size_t q = 0; q < np; q++) {
    fprintf(f, "%.12g,%zu,%zu", t, pairs[2 * q] + 1, pairs[2 * q + 1] + 1);
    put_pair(f, sys, pairs[2 * q], pairs[2 * q + 1]);
    fputc('\n', f);
  }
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
  if (nf == 2) put_pair(f, sys, 0, 1);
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

static double ck_next_after(const run_ctx *rc, double t) { return (floor(t / rc->ck_every) + 1.0) * rc->ck_every; }

/* Flush and sync a file, and give its length (what the checkpoint records). */
static int sync_len(FILE *f, int64_t *len) {
  if (fflush(f) != 0 || fsync(fileno(f)) != 0) return -1;
  const off_t pos = ftello(f);
  if (pos < 0) return -1;
  *len = (int64_t)pos;
  return 0;
}

/* May a checkpoint be taken at the step end t? Not when t falls just short of
 * an output time k dt_out within the driver's tolerance for "starts at an
 * output time": a run resumed there would observe t instead of k dt_out. */
static int checkpoint_allowed(const run_ctx *rc, double t) {
  if (!(rc->dt_out > 0.0)) return 1;
  const double kr = nearbyint(t / rc->dt_out), tk = kr * rc->dt_out;
  return !(tk > t && tk - t <= 1e-12 * fmax(1.0, fabs(t)));
}

/* The checkpoint at the step end t: the stepper's own state (no landing, no
 * interpolation), so that writing it does not change the steps. */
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
  rc->ck_status = hf_stepper_save_checkpoint_extra(rc->st, t, rc->ck_path, buf, sizeof buf);
  if (rc->ck_status != HF_OK) {
    /* the driver's "callback asked to stop" replaces the stepper's message */
    const char *m;
    hf_stepper_last_error(rc->st, &m);
    snprintf(rc->ck_msg, sizeof rc->ck_msg, "%s", m);
    rc->ck_error = 1;
    return -1;
  }
  rc->ck_next = ck_next_after(rc, t);
  return 0;
}

/* Closest end-bead distance over the pairs of fibers (NaN for fewer than two)
 * and, when pair is not NULL, that pair (the first in (i, j) order: the one a
 * stop_dend event found). */
static double closest_ends(const hf_system *sys, size_t *pair) {
  const size_t nf = hf_system_num_fibers(sys);
  double best = INFINITY;
  for (size_t i = 0; i < nf; i++)
    for (size_t j = i + 1; j < nf; j++) {
      double d;
      if (hf_pair_end_distance(sys, i, j, &d) == HF_OK && d < best) {
        best = d;
        if (pair != NULL) {
          pair[0] = i;
          pair[1] = j;
        }
      }
    }
  return isinf(best) ? NAN : best;
}

static int report_progress(run_ctx *rc, hf_stepper *st, double t) {
  if (rc->step_progress == NULL) return 0;
  hf_run_status *s = &rc->status;
  s->t = t;
  s->steps = hf_stepper_num_steps(st);
  s->rejected = hf_stepper_num_rejected(st);
  s->mobility_evals = hf_stepper_num_mobility_evals(st);
  s->dend = s->stop_dend > 0.0 ? closest_ends(rc->sys, NULL) : NAN;
  return rc->step_progress(s, rc->user_data);
}

/* After every accepted step: the interrupt flag, the checkpoint, the progress. */
static int on_step(hf_stepper *st, double t, void *ud) {
  run_ctx *rc = ud;
  if (rc->interrupt && *rc->interrupt) {
    rc->interrupted = (int)*rc->interrupt;
    return 1;
  }
  if (rc->ck_every > 0.0 && t >= rc->ck_next && checkpoint_allowed(rc, t) && write_checkpoint(rc, t) != 0)
    return -1;
  if (report_progress(rc, st, t) != 0) return -2;
  return 0;
}

static int observe(const hf_system *sys, double t, size_t k, void *ud) {
  run_ctx *rc = ud;
  (void)k;
  if (rc->skip_first) {
    rc->skip_first = 0;
    if (t == rc->skip_t) return 0;
  }
  write_row(rc->csv, sys, t);
  if (rc->xyz) write_frame(rc->xyz, sys, t);
  if (rc->pairs_csv) write_pair_rows(rc->pairs_csv, sys, t, rc->pairs, rc->np);
  if (ferror(rc->csv) || (rc->xyz && ferror(rc->xyz)) || (rc->pairs_csv && ferror(rc->pairs_csv))) {
    rc->io_error = 1;
    return -1;
  }
  if (rc->progress && rc->progress(t, rc->t_end, rc->user_data) != 0) return -2;
  return 0;
}

static int make_dir(hf_scene *sc, const char *dir) {
  if (mkdir(dir, 0777) == 0) return HF_OK;
  const int err = errno;
  struct stat st;
  if (err == EEXIST && stat(dir, &st) == 0) {
    if (S_ISDIR(st.st_mode)) return HF_OK;
    return hf__fail(&sc->err, HF_EIO, "cannot use '%s' as the output directory: it exists and is not a directory",
                    dir);
  }
  return hf__fail(&sc->err, HF_EIO, "cannot create output directory '%s': %s", dir, strerror(err));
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
    char *text = malloc(544 + count * 80);
    if (text == NULL) {
      rc = HF_ENOMEM;
      break;
    }
    char fields[512] = ""; /* the fiber's own material, if any */
    if (k < sc->nfib) hf__scene_fiber_fields(&sc->fib[k], fields, sizeof fields);
    size_t off = (size_t)sprintf(text, "beads %zu%s\n", count, fields);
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

/* pairs.csv of the interrupted run, cut after its rows at the checkpoint time
 * t_ck (the checkpoint records no length for it: its rows are in time order). */
static FILE *reopen_pairs_at(hf_scene *sc, const char *dir, double t_ck, int *rc) {
  char path[4096], line[1024], tck[32];
  snprintf(path, sizeof path, "%s/pairs.csv", dir);
  snprintf(tck, sizeof tck, "%.12g", t_ck); /* as the rows print it */
  const double tmax = strtod(tck, NULL);
  FILE *f = fopen(path, "r+");
  if (f == NULL) {
    *rc = hf__fail(&sc->err, HF_EIO, "cannot resume: cannot open %s: %s", path, strerror(errno));
    return NULL;
  }
  off_t keep = 0;
  int header = 1;
  while (fgets(line, sizeof line, f) != NULL && strchr(line, '\n') != NULL) {
    if (!header && !(strtod(line, NULL) <= tmax)) break;
    header = 0;
    keep = ftello(f);
  }
  if (keep <= 0 || ftruncate(fileno(f), keep) != 0 || fseeko(f, 0, SEEK_END) != 0) {
    *rc = hf__fail(&sc->err, HF_EIO, "cannot resume: cannot cut %s back to t = %s", path, tck);
    fclose(f);
    return NULL;
  }
  *rc = HF_OK;
  return f;
}

/* Load DIR/checkpoint into st and reopen the output files where it was written. */
static int resume_from(run_ctx *ctx, hf_scene *sc, hf_stepper *st, const char *outdir, double *t) {
  unsigned char b[CK_SCENE_SIZE];
  size_t ne = 0;
  int rc = hf_stepper_load_checkpoint_extra(st, t, ctx->ck_path, b, sizeof b, &ne);
  if (rc != HF_OK && !(rc == HF_EDIM && ne > sizeof b)) {
    const char *m;
    hf_stepper_last_error(st, &m);
    return hf__fail(&sc->err, rc, "cannot resume: %s", m);
  }
  if (ne != CK_SCENE_SIZE || memcmp(b, CK_SCENE_MAGIC, 8) != 0)
    return hf__fail(&sc->err, HF_EPARSE, "cannot resume: %s was not written by a scene run", ctx->ck_path);
  ck_scene ck;
  memcpy(&ck.fingerprint, b + 8, 8);
  memcpy(&ck.csv_len, b + 16, 8);
  memcpy(&ck.xyz_len, b + 24, 8);
  memcpy(&ck.cpu_seconds, b + 32, 8);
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
  if (ctx->np > 0 && (ctx->pairs_csv = reopen_pairs_at(sc, outdir, *t, &rc)) == NULL) return rc;
  ctx->skip_first = 1;
  ctx->skip_t = *t;
  return HF_OK;
}

/* ---- checks before a run ---- */

/* The files a run writes into its directory (pairs.csv and progress included,
 * for the versions that write them): what "a previous run" means. */
static const char *const run_files[] = {"observables.csv", "trajectory.xyz", "run.txt",  "final.scene",
                                        "checkpoint",      "checkpoint.tmp", "pairs.csv", "progress"};
#define N_RUN_FILES (sizeof run_files / sizeof run_files[0])

static int file_exists(const char *dir, const char *name) {
  char path[4096];
  struct stat sb;
  snprintf(path, sizeof path, "%s/%s", dir, name);
  return lstat(path, &sb) == 0;
}

/* Refuse (HF_EEXIST, listing them) or remove the previous run's files in dir. */
static int check_previous_run(hf_scene *sc, const char *dir, int overwrite) {
  char list[512] = "";
  size_t nfound = 0;
  for (size_t i = 0; i < N_RUN_FILES; i++) {
    if (!file_exists(dir, run_files[i])) continue;
    if (overwrite) {
      char path[4096];
      snprintf(path, sizeof path, "%s/%s", dir, run_files[i]);
      if (remove(path) != 0)
        return hf__fail(&sc->err, HF_EIO, "cannot remove %s of the previous run: %s", path, strerror(errno));
      continue;
    }
    const size_t l = strlen(list);
    snprintf(list + l, sizeof list - l, "%s%s", nfound ? ", " : "", run_files[i]);
    nfound++;
  }
  if (nfound > 0)
    return hf__fail(&sc->err, HF_EEXIST,
                    "%s holds the files of a previous run (%s): they are kept; continue that run from its "
                    "checkpoint or replace its files explicitly",
                    dir, list);
  return HF_OK;
}

static size_t scene_beads(const hf_scene *sc) {
  size_t n = 0;
  for (size_t i = 0; i < sc->nfib; i++) n += sc->fib[i].nbeads;
  return n;
}

/* Bytes of one value in observables.csv (%.12g and a comma) and of one bead
 * line of trajectory.xyz: typical sizes, for the plan only. */
#define CSV_VALUE_BYTES 16.0
#define XYZ_BEAD_BYTES 80.0

int hf_scene_planned_output(const hf_scene *sc, double *rows, double *bytes) {
  if (sc == NULL) return HF_EINVAL;
  const double span = sc->p.t_end - sc->p.t_start;
  const double r = sc->p.dt_out > 0.0 && span > 0.0 ? floor(span / sc->p.dt_out) + 2.0 : 2.0;
  const double nf = (double)sc->nfib;
  const double cols = 1.0 + 6.0 * nf + (nf == 2 ? 8.0 : 0.0);
  double b = r * cols * CSV_VALUE_BYTES;
  if (sc->p.trajectory) b += r * (80.0 + XYZ_BEAD_BYTES * (double)scene_beads(sc));
  b += r * (double)hf__scene_num_pairs(sc) * 11.0 * CSV_VALUE_BYTES; /* pairs.csv */
  if (rows) *rows = r;
  if (bytes) *bytes = b;
  return HF_OK;
}

static int check_output_size(hf_scene *sc, const char *dir) {
  double rows, bytes;
  hf_scene_planned_output(sc, &rows, &bytes);
  struct statvfs vfs;
  const double avail = statvfs(dir, &vfs) == 0 ? (double)vfs.f_bavail * (double)vfs.f_frsize : INFINITY;
  if (bytes <= HF_OUTPUT_LARGE_BYTES && bytes <= avail) return HF_OK;
  return hf__fail(&sc->err, HF_ENOSPC,
                  "the planned output is %.4g rows (t_end - t_start = %g over dt_out = %g), about %.3g GB%s, "
                  "more than %s (%.3g GB); raise dt_out, or allow it explicitly",
                  rows, sc->p.t_end - sc->p.t_start, sc->p.dt_out, bytes / 1e9,
                  sc->p.trajectory ? " with trajectory.xyz" : "",
                  bytes > avail ? "the free space in the output directory" : "the 1 GB limit",
                  (bytes > avail ? avail : HF_OUTPUT_LARGE_BYTES) / 1e9);
}

/* Parameters that make the run impossible, named for what they are (radius,
 * bead weight), before the system is built. */
static int check_parameters(hf_scene *sc) {
  const hf__scene_params *p = &sc->p;
  if (strcmp(p->stretching, "fene") == 0 && p->delta <= 0.0 && !(2.0 * p->radius < p->l0))
    return hf__fail(&sc->err, HF_EDOMAIN,
                    "radius = %g is too large for the bond length l0 = %g: the bead diameter 2 radius must be "
                    "below l0 (the finite-extension window delta = l0 - 2 radius is then positive)",
                    p->radius, p->l0);
  /* a bead settles one radius in a / v, v = w / (6 pi eta a): below ~1e3 dt_min
   * (the stepper's default 1e-12) no step resolves the motion */
  const double v = p->bead_weight / (6.0 * HF_PI * p->viscosity * p->radius), t_a = p->radius / fabs(v);
  if (p->bead_weight != 0.0 && !(t_a >= 1e-9))
    return hf__fail(&sc->err, HF_EDOMAIN,
                    "bead_weight = %g makes a bead settle one radius in %.3g time units (speed %.3g), too fast "
                    "for the integrator to resolve: reduce bead_weight or rescale the units",
                    p->bead_weight, t_a, v);
  return HF_OK;
}

/* "fiber F bead B" (both from 1) of system bead b. */
static void name_bead(const hf_system *sys, size_t b, char *buf, size_t len) {
  size_t f = 0, first = 0, count = 0;
  for (; f < hf_system_num_fibers(sys); f++) {
    hf_system_fiber_range(sys, f, &first, &count);
    if (b < first + count) break;
  }
  snprintf(buf, len, "fiber %zu bead %zu", f + 1, b - first + 1);
}

/* An initial state the model cannot run is an input error, not a physical
 * stop at t = 0. */
static int check_initial_state(hf_scene *sc, const hf_system *sys, const hf_mobility *mob, const hf_stepper *st) {
  const size_t n = hf_system_num_beads(sys), nf = hf_system_num_fibers(sys);
  const double *x = hf_system_positions(sys), a = hf_system_radius(sys), dia = 2.0 * a;
  char b1[64], b2[64];
  for (size_t f = 0; f < nf; f++) {
    int fene; /* each fiber's own bonds (per-fiber materials) */
    double l0, delta;
    hf__scene_fiber_bonds(sc, f, &fene, &l0, &delta);
    size_t first, count;
    hf_system_fiber_range(sys, f, &first, &count);
    /* coordinates: a bond must be resolved to 1e-3 of the window (FENE) or of l0 */
    const double scale = fene ? delta : l0;
    for (size_t i = first; i < first + count; i++) {
      const double m = fmax(fabs(x[3 * i]), fmax(fabs(x[3 * i + 1]), fabs(x[3 * i + 2])));
      if (!(4.0 * DBL_EPSILON * m <= 1e-3 * scale)) {
        name_bead(sys, i, b1, sizeof b1);
        return hf__fail(&sc->err, HF_EDOMAIN,
                        "%s has a coordinate of %g: too large for its bonds (length %g, %s %g) to be resolved "
                        "in double precision; place the fibers nearer the origin (|x| below %.3g)",
                        b1, m, l0, fene ? "finite-extension window half-width" : "bond length", scale,
                        1e-3 * scale / (4.0 * DBL_EPSILON));
      }
    }
    /* bonds inside the finite-extension window */
    for (size_t b = first; fene && b + 1 < first + count; b++) {
      const double dx = x[3 * b + 3] - x[3 * b], dy = x[3 * b + 4] - x[3 * b + 1], dz = x[3 * b + 5] - x[3 * b + 2];
      const double r = sqrt(dx * dx + dy * dy + dz * dz);
      if (!(fabs(r - l0) < delta))
        return hf__fail(&sc->err, HF_EDOMAIN,
                        "the bond between beads %zu and %zu of fiber %zu (from 1) has length %.17g, outside the "
                        "finite-extension window (%.17g, %.17g) = l0 -/+ delta",
                        b - first + 1, b - first + 2, f + 1, r, l0 - delta, l0 + delta);
    }
  }
  /* overlaps: none under the multipole model, coincident beads under none,
   * and no non-bonded gap already below the gap floor */
  const int multipole = strcmp(hf_mobility_name(mob), "multipole") == 0;
  const double gfloor = hf_stepper_gap_floor(st), lim = dia + fmax(gfloor, 0.0), lim2 = 1.0000001 * lim * lim;
  for (size_t f = 0; f < nf; f++) {
    size_t first, count;
    hf_system_fiber_range(sys, f, &first, &count);
    for (size_t i = first; i < first + count; i++)
      for (size_t j = i + 1; j < n; j++) {
        const double dx = x[3 * i] - x[3 * j], dy = x[3 * i + 1] - x[3 * j + 1], dz = x[3 * i + 2] - x[3 * j + 2];
        const double d2 = dx * dx + dy * dy + dz * dz;
        if (d2 > lim2) continue; /* clear of every rule below: no sqrt */
        const double d = sqrt(d2);
        const int bonded = j == i + 1 && j < first + count;
        const char *why = NULL;
        if (!(d > 1e-12 * dia))
          why = "coincide: no model is defined for beads at one place";
        else if (multipole && !(d > dia))
          why = "overlap or touch: the multipole model needs separate spheres";
        else if (!bonded && gfloor > 0.0 && d - dia < gfloor)
          why = "overlap or touch at the start: their surface gap is already below the gap floor (with "
                "mobility = rp, gap_floor = 0 allows overlapping beads)";
        if (why) {
          name_bead(sys, i, b1, sizeof b1);
          name_bead(sys, j, b2, sizeof b2);
          return hf__fail(&sc->err, HF_EDOMAIN,
                          "invalid initial state: %s and %s %s (centre distance %.6g, bead diameter %g, surface "
                          "gap %.6g, gap floor %g)",
                          b1, b2, why, d, dia, d - dia, gfloor);
        }
      }
  }
  return HF_OK;
}

/* A stepper that did not fit in memory: say how much it needed and what needs none. */
static void explain_stepper_failure(hf_scene *sc, const hf_system *sys, const hf_mobility *mob, int rc) {
  if (rc != HF_ENOMEM || strcmp(sc->p.stepper, "ros34pw2") != 0) return;
  const double n3 = 3.0 * (double)hf_system_num_beads(sys), gb = 4.0 * n3 * n3 * 8.0 / 1e9;
  const int matrix_free = strcmp(hf_mobility_name(mob), "multipole") != 0;
  char prev[HF_ERRMSG_LEN];
  snprintf(prev, sizeof prev, "%s", sc->err.msg);
  hf__fail(&sc->err, rc,
           "%s: stepper 'ros34pw2' needs four dense %.0f x %.0f matrices (3 x %zu beads), %.3g GB%s", prev, n3, n3,
           hf_system_num_beads(sys), gb,
           matrix_free ? "; stepper = dopri5 needs none under this mobility (matrix-free; "
                         "hydrofiber run --stepper dopri5)"
                       : "");
}

/* ---- the run ---- */

/* What run.txt says the run stopped by. */
static const char *stop_name(int r, int interrupted) {
  static const char *const reasons[] = {"failed", "t_end", "stop_dend", "observer", "gap_floor"};
  if (interrupted) return "signal"; /* also before the first step */
  if (r == HF_STOP_CALLBACK) return "observer";
  return reasons[r >= 0 && r <= 4 ? r : 0];
}

static void write_run_txt(run_ctx *ctx, hf_scene *sc, const char *outdir, hf_system *sys, hf_mobility *mob,
                          hf_stepper *st, double t, double cpu, int *rc) {
  char path[4096];
  FILE *info = open_in(outdir, "run.txt", path, sizeof path);
  if (info == NULL) {
    if (*rc == HF_OK) *rc = hf__fail(&sc->err, HF_EIO, "cannot write %s", path);
    return;
  }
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
  if (hf_mobility_order(mob) > 0) /* the path the solver setting takes for this size */
    fprintf(info, "solver_used = %s\n", hf_mobility_solver(mob, hf_system_num_beads(sys)));
  if (hf_mobility_far_field_order(mob) > 0) /* the last iterative prepare summed the far field by the FMM */
    fprintf(info, "far_field_order = %d\n", hf_mobility_far_field_order(mob));
  fprintf(info, "fibers = %zu\nbeads = %zu\n", hf_system_num_fibers(sys), hf_system_num_beads(sys));
  for (size_t k = 0; k < sc->nfib; k++) /* fibers of their own material (from 1) */
    if (sc->fib[k].mat_set) {
      char fields[512];
      hf__scene_fiber_fields(&sc->fib[k], fields, sizeof fields);
      fprintf(info, "fiber%zu_material =%s\n", k + 1, fields);
    }
  fprintf(info, "status = %d (%s)\nstop_reason = %s\nt_final = %.17g\n", *rc, hf_strerror(*rc),
          stop_name(r, ctx->interrupted), t);
  if (ctx->interrupted) fprintf(info, "interrupt = %d\n", ctx->interrupted);
  char w[256]; /* the paper's values the scene left out */
  for (size_t i = 0; hf_scene_warning(sc, i, w, sizeof w) == HF_OK; i++) fprintf(info, "warning = %s\n", w);
  if (sc->stop_pair[0] != SIZE_MAX) fprintf(info, "stop_pair = %zu %zu\n", sc->stop_pair[0] + 1, sc->stop_pair[1] + 1);
  if (*rc != HF_OK) fprintf(info, "message = %s\n", sc->err.msg);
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
  if (fclose(info) != 0 && *rc == HF_OK) *rc = hf__fail(&sc->err, HF_EIO, "write error in run.txt");
}

/* mode: 0 fresh run, 1 resume; checked: the policy of hf_scene_run_checked() (-1: hf_scene_run()). */
static int run_scene(hf_scene *sc, const char *outdir, run_ctx *ctx, double *t_final, int *stop, int resume,
                     int checked) {
  if (sc == NULL) return HF_EINVAL;
  if (outdir == NULL) return hf__fail(&sc->err, HF_EINVAL, "output directory is NULL");
  if (!(sc->p.t_end >= sc->p.t_start))
    return hf__fail(&sc->err, HF_EINVAL, "t_end (%g) is before t_start (%g)", sc->p.t_end, sc->p.t_start);
  int rc;
  if ((rc = check_parameters(sc)) != HF_OK) return rc;
  /* a previous run is refused before anything costly (the stepper's matrices) */
  if (checked >= 0 && (checked & 3) == HF_OUTPUT_REFUSE && (rc = check_previous_run(sc, outdir, 0)) != HF_OK)
    return rc;
  hf_system *sys = NULL;
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  char path[4096], ck_path[4096];
  snprintf(ck_path, sizeof ck_path, "%s/checkpoint", outdir);
  ctx->sc = sc;
  ctx->t_end = sc->p.t_end;
  ctx->ck_path = ck_path;
  ctx->ck_every = sc->p.checkpoint_every;
  ctx->dt_out = sc->p.dt_out;
  ctx->fingerprint = hf__scene_fingerprint(sc);
  double t = sc->p.t_start;
  if ((rc = hf_scene_build_system(sc, &sys)) || (rc = hf_scene_build_mobility(sc, &mob))) goto done;
  if ((rc = hf_scene_build_stepper(sc, sys, mob, &st)) != HF_OK) {
    explain_stepper_failure(sc, sys, mob, rc);
    goto done;
  }
  ctx->st = st;
  ctx->sys = sys;
  sc->stop_pair[0] = sc->stop_pair[1] = SIZE_MAX;
  if ((rc = hf__scene_pairs(sc, hf_system_num_fibers(sys), &ctx->pairs, &ctx->np)) != HF_OK) goto done;
  if (!resume && (rc = check_initial_state(sc, sys, mob, st)) != HF_OK) goto done;
  if ((rc = make_dir(sc, outdir)) != HF_OK) goto done;
  if (checked >= 0) {
    /* removed only now that the new run is known to be valid */
    if ((checked & 3) == HF_OUTPUT_OVERWRITE && (rc = check_previous_run(sc, outdir, 1)) != HF_OK) goto done;
    if (!(checked & HF_OUTPUT_ALLOW_LARGE) && (rc = check_output_size(sc, outdir)) != HF_OK) goto done;
  }
  if (resume) {
    if ((rc = resume_from(ctx, sc, st, outdir, &t)) != HF_OK) goto done;
    setvbuf(ctx->csv, NULL, _IOLBF, 0);
    if (ctx->pairs_csv) setvbuf(ctx->pairs_csv, NULL, _IOLBF, 0);
    goto integrate;
  }
  /* a checkpoint of an earlier run in outdir no longer matches its files */
  remove(ck_path);
  snprintf(path, sizeof path, "%s/checkpoint.tmp", outdir);
  remove(path);
  ctx->csv = open_in(outdir, "observables.csv", path, sizeof path);
  if (ctx->csv == NULL) {
    rc = hf__fail(&sc->err, HF_EIO, "cannot write %s: %s", path, strerror(errno));
    goto done;
  }
  /* whole rows only: a run killed from outside keeps every row it wrote */
  setvbuf(ctx->csv, NULL, _IOLBF, 0);
  write_header(ctx->csv, hf_system_num_fibers(sys));
  if (ctx->np > 0) {
    ctx->pairs_csv = open_in(outdir, "pairs.csv", path, sizeof path);
    if (ctx->pairs_csv == NULL) {
      rc = hf__fail(&sc->err, HF_EIO, "cannot write %s: %s", path, strerror(errno));
      goto done;
    }
    setvbuf(ctx->pairs_csv, NULL, _IOLBF, 0);
    fputs(PAIRS_HEADER, ctx->pairs_csv);
  }
  if (sc->p.trajectory) {
    ctx->xyz = open_in(outdir, "trajectory.xyz", path, sizeof path);
    if (ctx->xyz == NULL) {
      rc = hf__fail(&sc->err, HF_EIO, "cannot write %s: %s", path, strerror(errno));
      goto done;
    }
  }
integrate:
  if (ctx->ck_every > 0.0) ctx->ck_next = ck_next_after(ctx, t);
  ctx->status = (hf_run_status){.struct_size = sizeof(hf_run_status), .t_start = t, .t_end = sc->p.t_end,
                                .beads = hf_system_num_beads(sys), .stop_dend = sc->p.stop_dend};
  ctx->c0 = clock();
  hf_stepper_set_step_callback(st, on_step, ctx);
  if (ctx->interrupt && *ctx->interrupt) {
    ctx->interrupted = (int)*ctx->interrupt;
    rc = HF_OK;
  } else if (report_progress(ctx, st, t) != 0) {
    rc = hf__fail(&sc->err, HF_EUSER, "the progress callback asked to stop");
  } else {
    rc = hf_stepper_integrate(st, &t, sc->p.t_end, sc->p.dt_out, observe, ctx);
  }
  /* interrupted: a checkpoint at this step's end, to resume from */
  if (rc == HF_OK && ctx->interrupted && ctx->ck_every > 0.0 && checkpoint_allowed(ctx, t) &&
      write_checkpoint(ctx, t) != 0)
    rc = HF_EIO;
  /* cumulative over the resumed runs (the time lost after the last checkpoint is not counted) */
  const double cpu = ctx->cpu_before + (double)(clock() - ctx->c0) / CLOCKS_PER_SEC;
  if (rc != HF_OK) {
    const char *m;
    hf_stepper_last_error(st, &m);
    if (ctx->ck_error)
      rc = hf__fail(&sc->err, ctx->ck_status, "checkpoint at t = %.12g failed: %s", t, ctx->ck_msg);
    else if (ctx->io_error)
      rc = hf__fail(&sc->err, HF_EIO, "write error in %s", outdir);
    else if (rc != HF_EUSER || sc->err.status != HF_EUSER)
      rc = hf__fail(&sc->err, rc, "run stopped at t = %.12g: %s", t, m);
  }
  if (t_final) *t_final = t;
  if (stop) *stop = ctx->interrupted ? HF_STOP_CALLBACK : hf_stepper_stop_reason(st);
  if (!ctx->interrupted && hf_stepper_stop_reason(st) == HF_STOP_EVENT) (void)closest_ends(sys, sc->stop_pair);
  /* run.txt and final.scene are written whatever happened, for the record and to resume */
  write_run_txt(ctx, sc, outdir, sys, mob, st, t, cpu, &rc);
  snprintf(path, sizeof path, "%s/final.scene", outdir);
  int frc = write_final(sc, sys, t, path);
  if (frc != HF_OK && rc == HF_OK) rc = hf__fail(&sc->err, frc, "cannot write %s", path);
done:
  if (ctx->csv && fclose(ctx->csv) != 0 && rc == HF_OK) rc = hf__fail(&sc->err, HF_EIO, "write error in observables.csv");
  if (ctx->xyz && fclose(ctx->xyz) != 0 && rc == HF_OK) rc = hf__fail(&sc->err, HF_EIO, "write error in trajectory.xyz");
  if (ctx->pairs_csv && fclose(ctx->pairs_csv) != 0 && rc == HF_OK) rc = hf__fail(&sc->err, HF_EIO, "write error in pairs.csv");
  ctx->csv = ctx->xyz = ctx->pairs_csv = NULL;
  free(ctx->pairs);
  ctx->pairs = NULL;
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return rc;
}

int hf_scene_run(hf_scene *sc, const char *outdir, hf_progress_fn progress, void *user_data,
                 double *t_final, int *stop) {
  run_ctx ctx = {.progress = progress, .user_data = user_data};
  return run_scene(sc, outdir, &ctx, t_final, stop, 0, -1);
}

int hf_scene_resume(hf_scene *sc, const char *outdir, hf_progress_fn progress, void *user_data,
                    double *t_final, int *stop) {
  run_ctx ctx = {.progress = progress, .user_data = user_data};
  return run_scene(sc, outdir, &ctx, t_final, stop, 1, -1);
}

int hf_scene_run_checked(hf_scene *sc, const char *outdir, int policy, const volatile sig_atomic_t *interrupt,
                         hf_run_progress_fn progress, void *user_data, double *t_final, int *stop) {
  if (sc == NULL) return HF_EINVAL;
  const int mode = policy & ~HF_OUTPUT_ALLOW_LARGE;
  if (mode != HF_OUTPUT_REFUSE && mode != HF_OUTPUT_OVERWRITE && mode != HF_OUTPUT_RESUME)
    return hf__fail(&sc->err, HF_EINVAL, "unknown output policy %d", policy);
  run_ctx ctx = {.step_progress = progress, .user_data = user_data, .interrupt = interrupt};
  return run_scene(sc, outdir, &ctx, t_final, stop, mode == HF_OUTPUT_RESUME, policy);
}
