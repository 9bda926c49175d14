/* Checkpoints of steppers: a run continued from a checkpoint in fresh handles
 * is bit-identical to an uninterrupted one (positions and every counter), for
 * explicit, adaptive and implicit steppers with the rp and the multipole
 * mobility; truncated, corrupt and mismatched files fail with the documented
 * status and a message, and leave the stepper unchanged; the scene-level
 * resume continues the output files byte for byte. */
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "hydrofiber.h"
#include "test_util.h"

/* ---- helpers ---- */

typedef struct run {
  hf_scene *sc;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
} run;

/* The S1 scene with the given mobility, stepper and extra "key = value" lines. */
static void make_run(run *r, const char *mobility, const char *stepper, const char *extra) {
  char path[1024], text[512];
  snprintf(path, sizeof path, "%s/examples/scenes/S1.scene", HF_SOURCE_DIR);
  assert_int_equal(hf_scene_create(&r->sc), HF_OK);
  assert_int_equal(hf_scene_load_file(r->sc, path), HF_OK);
  /* tolerances explicit (the scene file's may change); extra overrides them */
  snprintf(text, sizeof text, "mobility = %s\nstepper = %s\nrtol = 1e-8\natol = 1e-10\n%s", mobility, stepper,
           extra ? extra : "");
  assert_int_equal(hf_scene_parse_string(r->sc, text, "test"), HF_OK);
  assert_int_equal(hf_scene_build_system(r->sc, &r->sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(r->sc, &r->mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(r->sc, r->sys, r->mob, &r->st), HF_OK);
}

static void free_run(run *r) {
  hf_stepper_destroy(&r->st);
  hf_mobility_destroy(&r->mob);
  hf_system_destroy(&r->sys);
  hf_scene_destroy(&r->sc);
}

typedef struct counters {
  size_t v[8];
  double last_dt;
} counters;

static counters get_counters(const hf_stepper *st) {
  counters c = {{hf_stepper_num_steps(st), hf_stepper_num_rejected(st), hf_stepper_num_force_evals(st),
                 hf_stepper_num_mobility_evals(st), hf_stepper_num_jacobian_evals(st),
                 hf_stepper_num_linear_solves(st), hf_stepper_num_mobility_matrices(st),
                 hf_stepper_num_mobility_reuses(st)},
                hf_stepper_last_dt(st)};
  return c;
}

static void tmp_dir(char *dir, size_t len) {
  snprintf(dir, len, "/tmp/hf_ckpt_XXXXXX");
  assert_non_null(mkdtemp(dir));
}

static void rm_rf(const char *dir) {
  char cmd[1100];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  assert_int_equal(system(cmd), 0);
}

/* Counts the observer calls (the driver's output times, as the scene run sees them). */
static int count_obs(const hf_system *sys, double t, size_t k, void *ud) {
  (void)sys;
  (void)t;
  (void)k;
  ++*(size_t *)ud;
  return 0;
}

/* Run to t1 without a break; to t0, checkpoint, destroy everything, load
 * into fresh handles, on to t1: the same bits and the same counters. */
static void check_resume_identical(const char *mobility, const char *stepper, const char *extra,
                                   double t0, double t1, double dt_out) {
  char dir[64], path[128];
  tmp_dir(dir, sizeof dir);
  snprintf(path, sizeof path, "%s/ck", dir);

  run a;
  make_run(&a, mobility, stepper, extra);
  double t = 0.0;
  size_t nobs_a = 0;
  /* also through t0: integrate lands on its t_end (dense output interpolates
   * the output times in between), so the uninterrupted run stops there too */
  assert_int_equal(hf_stepper_integrate(a.st, &t, t0, dt_out, count_obs, &nobs_a), HF_OK);
  assert_int_equal(hf_stepper_integrate(a.st, &t, t1, dt_out, count_obs, &nobs_a), HF_OK);
  assert_true(t == t1);
  const size_t n3 = 3 * hf_system_num_beads(a.sys);
  double *xa = malloc(n3 * sizeof *xa);
  assert_non_null(xa);
  memcpy(xa, hf_system_positions(a.sys), n3 * sizeof *xa);
  const counters ca = get_counters(a.st);
  free_run(&a);

  run b;
  make_run(&b, mobility, stepper, extra);
  t = 0.0;
  size_t nobs_b = 0;
  assert_int_equal(hf_stepper_integrate(b.st, &t, t0, dt_out, count_obs, &nobs_b), HF_OK);
  assert_int_equal(hf_stepper_save_checkpoint(b.st, t, path), HF_OK);
  free_run(&b);
  char tmp[160];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  assert_int_equal(access(tmp, F_OK), -1); /* renamed away */

  run c;
  make_run(&c, mobility, stepper, extra);
  double tc = -1.0;
  assert_int_equal(hf_stepper_load_checkpoint(c.st, &tc, path), HF_OK);
  assert_true(tc == t0);
  /* the driver observes its start time again: the scene run skips that row */
  assert_int_equal(hf_stepper_integrate(c.st, &tc, t1, dt_out, count_obs, &nobs_b), HF_OK);
  assert_true(tc == t1);
  assert_int_equal(nobs_b, nobs_a);
  if (memcmp(xa, hf_system_positions(c.sys), n3 * sizeof *xa) != 0) {
    const double *xc = hf_system_positions(c.sys);
    for (size_t i = 0; i < n3; i++)
      if (memcmp(&xa[i], &xc[i], sizeof *xa) != 0)
        fail_msg("%s/%s: position %zu differs: %.17g vs %.17g", mobility, stepper, i, xa[i], xc[i]);
  }
  const counters cc = get_counters(c.st);
  static const char *const names[8] = {"steps", "rejected", "force_evals", "mobility_evals",
                                       "jacobian_evals", "linear_solves", "mobility_matrices",
                                       "mobility_reuses"};
  for (int i = 0; i < 8; i++)
    if (ca.v[i] != cc.v[i]) fail_msg("%s/%s: %s %zu vs %zu", mobility, stepper, names[i], ca.v[i], cc.v[i]);
  assert_memory_equal(&ca.last_dt, &cc.last_dt, sizeof ca.last_dt);
  assert_true(ca.v[0] > 10); /* a real run, not a single step */
  if (strcmp(stepper, "ros34pw2") == 0) assert_true(cc.v[7] > 0); /* the cached matrix was reused */
  free_run(&c);
  free(xa);
  rm_rf(dir);
}

/* ---- bit-identity ---- */

static void test_dopri5_rp(void **state) {
  (void)state;
  check_resume_identical("rp", "dopri5", NULL, 20.0, 40.0, 1.0);
}

static void test_dopri5_multipole(void **state) {
  (void)state;
  check_resume_identical("multipole", "dopri5", "order = 3\nlubrication = on\n", 10.0, 20.0, 1.0);
}

static void test_ros34pw2_rp(void **state) {
  (void)state;
  check_resume_identical("rp", "ros34pw2", "rtol = 1e-6\natol = 1e-8\n", 20.0, 40.0, 1.0);
}

static void test_ros34pw2_multipole(void **state) {
  (void)state;
  check_resume_identical("multipole", "ros34pw2", "order = 3\nlubrication = on\nrtol = 1e-6\natol = 1e-8\n",
                         10.0, 20.0, 1.0);
}

static void test_rk4_rp(void **state) {
  (void)state;
  check_resume_identical("rp", "rk4", "dt = 0.01\n", 5.0, 10.0, 0.5);
}

static void test_rk4_multipole(void **state) {
  (void)state;
  check_resume_identical("multipole", "rk4", "order = 3\nlubrication = on\ndt = 0.01\n", 1.0, 2.0, 0.5);
}

/* The stop event and its own state are restored too. */
static void test_dopri5_event(void **state) {
  (void)state;
  check_resume_identical("rp", "dopri5", "stop_dend = 0.5\n", 10.0, 30.0, 1.0);
}

/* ---- bad files ---- */

static long file_size(const char *path) {
  struct stat sb;
  assert_int_equal(stat(path, &sb), 0);
  return (long)sb.st_size;
}

static unsigned char *read_all(const char *path, long *n) {
  *n = file_size(path);
  unsigned char *b = malloc((size_t)*n + 1);
  assert_non_null(b);
  FILE *f = fopen(path, "rb");
  assert_non_null(f);
  assert_int_equal(fread(b, 1, (size_t)*n, f), (size_t)*n);
  fclose(f);
  return b;
}

static void write_all(const char *path, const unsigned char *b, long n) {
  FILE *f = fopen(path, "wb");
  assert_non_null(f);
  if (n > 0) assert_int_equal(fwrite(b, 1, (size_t)n, f), (size_t)n);
  fclose(f);
}

/* load fails with status, with a message, and leaves st and its positions as they were */
static void expect_load_fails(hf_stepper *st, const hf_system *sys, const char *path, int status) {
  const size_t n3 = 3 * hf_system_num_beads(sys);
  double *x0 = malloc(n3 * sizeof *x0);
  assert_non_null(x0);
  memcpy(x0, hf_system_positions(sys), n3 * sizeof *x0);
  const counters c0 = get_counters(st);
  double t = 123.0;
  const int rc = hf_stepper_load_checkpoint(st, &t, path);
  if (rc != status) {
    const char *m;
    hf_stepper_last_error(st, &m);
    fail_msg("loading %s: %d (%s: %s), expected %d", path, rc, hf_strerror(rc), m, status);
  }
  const char *msg = NULL;
  assert_int_equal(hf_stepper_last_error(st, &msg), status);
  assert_non_null(msg);
  assert_true(msg[0] != '\0');
  assert_true(t == 123.0);
  assert_memory_equal(x0, hf_system_positions(sys), n3 * sizeof *x0);
  const counters c1 = get_counters(st);
  assert_memory_equal(c0.v, c1.v, sizeof c0.v);
  free(x0);
}

static void test_bad_files(void **state) {
  (void)state;
  char dir[64], good[128], bad[128];
  tmp_dir(dir, sizeof dir);
  snprintf(good, sizeof good, "%s/good", dir);
  snprintf(bad, sizeof bad, "%s/bad", dir);
  run a;
  make_run(&a, "rp", "dopri5", NULL);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(a.st, &t, 3.0, 1.0, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_save_checkpoint(a.st, t, good), HF_OK);
  long n;
  unsigned char *b = read_all(good, &n);
  assert_true(n > 200);

  /* a fresh stepper of the same kind to load into */
  run r;
  make_run(&r, "rp", "dopri5", NULL);
  double tr = 0.0;
  assert_int_equal(hf_stepper_integrate(r.st, &tr, 1.0, 1.0, NULL, NULL), HF_OK);

  expect_load_fails(r.st, r.sys, "/nonexistent/dir/ck", HF_EIO);
  write_all(bad, b, 0); /* empty */
  expect_load_fails(r.st, r.sys, bad, HF_EIO);
  write_all(bad, b, 50); /* inside the header */
  expect_load_fails(r.st, r.sys, bad, HF_EIO);
  write_all(bad, b, n - 1); /* the trailer cut */
  expect_load_fails(r.st, r.sys, bad, HF_EIO);
  write_all(bad, b, n / 2);
  expect_load_fails(r.st, r.sys, bad, HF_EIO);
  write_all(bad, (const unsigned char *)"radius = 0.5\nfiber 4 0 0 0 90 0\n", 33); /* a scene file */
  expect_load_fails(r.st, r.sys, bad, HF_EPARSE);
  unsigned char *c = malloc((size_t)n + 8);
  assert_non_null(c);
  /* one flipped bit anywhere in the payload, extra or trailer: checksum */
  const long where[4] = {200, n / 2, n - 20, n - 1};
  for (int i = 0; i < 4; i++) {
    memcpy(c, b, (size_t)n);
    c[where[i]] ^= 0x10;
    write_all(bad, c, n);
    expect_load_fails(r.st, r.sys, bad, HF_EPARSE);
  }
  /* unknown format version, other byte order */
  memcpy(c, b, (size_t)n);
  c[8] = 99;
  write_all(bad, c, n);
  expect_load_fails(r.st, r.sys, bad, HF_EPARSE);
  memcpy(c, b, (size_t)n);
  for (int i = 0; i < 4; i++) c[12 + i] = b[15 - i];
  write_all(bad, c, n);
  expect_load_fails(r.st, r.sys, bad, HF_EPARSE);
  /* bytes after the end */
  memcpy(c, b, (size_t)n);
  memcpy(c + n, "garbage!", 8);
  write_all(bad, c, n + 8);
  expect_load_fails(r.st, r.sys, bad, HF_EPARSE);
  free(c);

  /* another stepper, bead count, mobility, system */
  run o;
  make_run(&o, "rp", "rk4", "dt = 0.01\n");
  expect_load_fails(o.st, o.sys, good, HF_EINVAL);
  free_run(&o);
  make_run(&o, "rp", "dopri5", "fiber 4 0 4 0 110 0\n"); /* three fibers */
  expect_load_fails(o.st, o.sys, good, HF_EDIM);
  free_run(&o);
  make_run(&o, "free", "dopri5", NULL);
  expect_load_fails(o.st, o.sys, good, HF_EINVAL);
  free_run(&o);
  make_run(&o, "rp", "dopri5", "A = 2\n"); /* other bending stiffness */
  expect_load_fails(o.st, o.sys, good, HF_EINVAL);
  free_run(&o);
  make_run(&o, "multipole", "dopri5", "lubrication = off\n");
  expect_load_fails(o.st, o.sys, good, HF_EINVAL);
  free_run(&o);

  /* after all that, the good file loads and the stepper goes on */
  double tl = 0.0;
  assert_int_equal(hf_stepper_load_checkpoint(r.st, &tl, good), HF_OK);
  assert_true(tl == t);
  assert_int_equal(hf_stepper_integrate(r.st, &tl, 5.0, 1.0, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_integrate(a.st, &t, 5.0, 1.0, NULL, NULL), HF_OK);
  assert_memory_equal(hf_system_positions(a.sys), hf_system_positions(r.sys),
                      3 * hf_system_num_beads(a.sys) * sizeof(double));

  /* saving: bad arguments, a directory that does not exist (no temporary left) */
  assert_int_equal(hf_stepper_save_checkpoint(NULL, 0.0, good), HF_EINVAL);
  assert_int_equal(hf_stepper_save_checkpoint(r.st, 0.0, NULL), HF_EINVAL);
  assert_int_equal(hf_stepper_save_checkpoint(r.st, 0.0, ""), HF_EINVAL);
  assert_int_equal(hf_stepper_save_checkpoint(r.st, NAN, good), HF_EINVAL);
  char nodir[160];
  snprintf(nodir, sizeof nodir, "%s/no/such/dir/ck", dir);
  assert_int_equal(hf_stepper_save_checkpoint(r.st, 0.0, nodir), HF_EIO);
  const char *msg;
  assert_int_equal(hf_stepper_last_error(r.st, &msg), HF_EIO);
  assert_non_null(strstr(msg, "no/such/dir"));
  double td;
  assert_int_equal(hf_stepper_load_checkpoint(NULL, &td, good), HF_EINVAL);
  assert_int_equal(hf_stepper_load_checkpoint(r.st, NULL, good), HF_EINVAL);
  assert_int_equal(hf_stepper_load_checkpoint(r.st, &td, NULL), HF_EINVAL);

  free(b);
  free_run(&r);
  free_run(&a);
  rm_rf(dir);
}

/* Overwriting a checkpoint keeps one complete file (old or new), never a mix. */
static void test_overwrite(void **state) {
  (void)state;
  char dir[64], path[128];
  tmp_dir(dir, sizeof dir);
  snprintf(path, sizeof path, "%s/ck", dir);
  run a;
  make_run(&a, "rp", "ros34pw2", NULL);
  double t = 0.0;
  for (int k = 1; k <= 3; k++) {
    assert_int_equal(hf_stepper_integrate(a.st, &t, k, 1.0, NULL, NULL), HF_OK);
    assert_int_equal(hf_stepper_save_checkpoint(a.st, t, path), HF_OK);
  }
  run b;
  make_run(&b, "rp", "ros34pw2", NULL);
  double tb;
  assert_int_equal(hf_stepper_load_checkpoint(b.st, &tb, path), HF_OK);
  assert_true(tb == 3.0);
  /* the implicit stepper's file holds two 3M x 3M matrices */
  const size_t n3 = 3 * hf_system_num_beads(a.sys);
  assert_true(file_size(path) > (long)(2 * n3 * n3 * sizeof(double)));
  free_run(&b);
  free_run(&a);
  rm_rf(dir);
}

/* ---- the scene run: checkpoints at output times, resume ---- */

static char *slurp(const char *path, long *n) {
  struct stat sb;
  if (stat(path, &sb) != 0) return NULL;
  return (char *)read_all(path, n);
}

/* run.txt without its cpu_seconds line (the only line that differs). */
static char *run_txt(const char *dir) {
  char path[256];
  snprintf(path, sizeof path, "%s/run.txt", dir);
  long n;
  char *s = slurp(path, &n);
  assert_non_null(s);
  s[n] = '\0';
  char *c = strstr(s, "cpu_seconds = ");
  assert_non_null(c);
  char *e = strchr(c, '\n');
  memmove(c, e + 1, strlen(e + 1) + 1);
  return s;
}

static void expect_same_file(const char *d1, const char *d2, const char *name) {
  char p1[256], p2[256];
  snprintf(p1, sizeof p1, "%s/%s", d1, name);
  snprintf(p2, sizeof p2, "%s/%s", d2, name);
  long n1, n2;
  char *a = slurp(p1, &n1), *b = slurp(p2, &n2);
  assert_non_null(a);
  assert_non_null(b);
  if (n1 != n2 || memcmp(a, b, (size_t)n1) != 0) fail_msg("%s differs between %s and %s", name, d1, d2);
  free(a);
  free(b);
}

static void scene_for(hf_scene **sc, const char *t_end) {
  char path[1024];
  snprintf(path, sizeof path, "%s/examples/scenes/S1.scene", HF_SOURCE_DIR);
  assert_int_equal(hf_scene_create(sc), HF_OK);
  assert_int_equal(hf_scene_load_file(*sc, path), HF_OK);
  assert_int_equal(hf_scene_parse_string(*sc,
                                         "mobility = rp\nstepper = ros34pw2\nrtol = 1e-7\natol = 1e-9\n"
                                         "dt_out = 0.5\ncheckpoint_every = 4\ntrajectory = 1\n",
                                         "test"),
                   HF_OK);
  assert_int_equal(hf_scene_set(*sc, "t_end", t_end), HF_OK);
}

static void test_scene_resume(void **state) {
  (void)state;
  char dir[64], full[128], part[128];
  tmp_dir(dir, sizeof dir);
  snprintf(full, sizeof full, "%s/full", dir);
  snprintf(part, sizeof part, "%s/part", dir);
  hf_scene *sc;
  scene_for(&sc, "30");
  assert_int_equal(hf_scene_run(sc, full, NULL, NULL, NULL, NULL), HF_OK);
  hf_scene_destroy(&sc);
  /* stopped at t = 15 (as a kill would, the last checkpoint at 12), then resumed to 30 */
  scene_for(&sc, "15");
  assert_int_equal(hf_scene_run(sc, part, NULL, NULL, NULL, NULL), HF_OK);
  hf_scene_destroy(&sc);
  scene_for(&sc, "30");
  double tf = 0;
  int stop = 0;
  assert_int_equal(hf_scene_resume(sc, part, NULL, NULL, &tf, &stop), HF_OK);
  assert_true(tf == 30.0);
  assert_int_equal(stop, HF_STOP_TEND);
  hf_scene_destroy(&sc);
  expect_same_file(full, part, "observables.csv");
  expect_same_file(full, part, "trajectory.xyz");
  expect_same_file(full, part, "final.scene");
  {
    /* the last checkpoint (t = 28): the same but for the CPU time (the
     * scene section's 5th word) and hence the checksum */
    char p1[160], p2[160];
    snprintf(p1, sizeof p1, "%s/checkpoint", full);
    snprintf(p2, sizeof p2, "%s/checkpoint", part);
    long n1, n2;
    unsigned char *c1 = read_all(p1, &n1), *c2 = read_all(p2, &n2);
    assert_int_equal(n1, n2);
    assert_memory_equal(c1, c2, (size_t)n1 - 24);
    free(c1);
    free(c2);
  }
  char *r1 = run_txt(full), *r2 = run_txt(part);
  assert_string_equal(r1, r2);
  free(r1);
  free(r2);
  /* resuming again (from the last checkpoint, at 28) gives the same files again */
  scene_for(&sc, "30");
  assert_int_equal(hf_scene_resume(sc, part, NULL, NULL, NULL, NULL), HF_OK);
  hf_scene_destroy(&sc);
  expect_same_file(full, part, "observables.csv");
  expect_same_file(full, part, "trajectory.xyz");

  /* another scene, a missing checkpoint, t_end before the checkpoint */
  const char *msg;
  scene_for(&sc, "30");
  assert_int_equal(hf_scene_set(sc, "rtol", "1e-6"), HF_OK);
  assert_int_equal(hf_scene_resume(sc, part, NULL, NULL, NULL, NULL), HF_EINVAL);
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "another scene"));
  assert_int_equal(hf_scene_set(sc, "rtol", "1e-7"), HF_OK);
  assert_int_equal(hf_scene_set(sc, "t_end", "20"), HF_OK);
  assert_int_equal(hf_scene_resume(sc, part, NULL, NULL, NULL, NULL), HF_EINVAL);
  char none[160];
  snprintf(none, sizeof none, "%s/none", dir);
  assert_int_equal(hf_scene_resume(sc, none, NULL, NULL, NULL, NULL), HF_EIO);
  assert_int_equal(hf_scene_resume(NULL, part, NULL, NULL, NULL, NULL), HF_EINVAL);
  hf_scene_destroy(&sc);
  /* a checkpoint written by the stepper API alone has no scene section */
  run a;
  make_run(&a, "rp", "ros34pw2", "rtol = 1e-7\natol = 1e-9\n");
  char ck[160];
  snprintf(ck, sizeof ck, "%s/checkpoint", part);
  assert_int_equal(hf_stepper_save_checkpoint(a.st, 0.0, ck), HF_OK);
  free_run(&a);
  scene_for(&sc, "30");
  assert_int_equal(hf_scene_resume(sc, part, NULL, NULL, NULL, NULL), HF_EPARSE);
  hf_scene_destroy(&sc);
  rm_rf(dir);
}

/* Checkpoints do not change the run: the same rows with and without them. */
static void test_scene_checkpoints_inert(void **state) {
  (void)state;
  char dir[64], with[128], without[128];
  tmp_dir(dir, sizeof dir);
  snprintf(with, sizeof with, "%s/with", dir);
  snprintf(without, sizeof without, "%s/without", dir);
  hf_scene *sc;
  scene_for(&sc, "10");
  assert_int_equal(hf_scene_run(sc, with, NULL, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf_scene_set(sc, "checkpoint_every", "0"), HF_OK);
  assert_int_equal(hf_scene_run(sc, without, NULL, NULL, NULL, NULL), HF_OK);
  hf_scene_destroy(&sc);
  /* checkpoints at step ends: the same steps, the same bytes */
  expect_same_file(with, without, "observables.csv");
  expect_same_file(with, without, "trajectory.xyz");
  /* and the same statistics (the steps) in run.txt */
  {
    char *r1 = run_txt(with), *r2 = run_txt(without);
    const char *k[] = {"\nsteps = ", "\nrejected = ", "\nmobility_evals = ", "\nt_final = "};
    for (size_t i = 0; i < 4; i++) {
      const char *a = strstr(r1, k[i]), *b = strstr(r2, k[i]);
      assert_non_null(a);
      assert_non_null(b);
      assert_int_equal(strcspn(a + 1, "\n"), strcspn(b + 1, "\n"));
      assert_memory_equal(a, b, strcspn(a + 1, "\n") + 1);
    }
    free(r1);
    free(r2);
  }
  char p[160];
  snprintf(p, sizeof p, "%s/checkpoint", without);
  assert_int_equal(access(p, F_OK), -1);
  /* a fresh run removes an old checkpoint that no longer matches its files */
  snprintf(p, sizeof p, "%s/checkpoint", with);
  assert_int_equal(access(p, F_OK), 0);
  scene_for(&sc, "10");
  assert_int_equal(hf_scene_set(sc, "checkpoint_every", "0"), HF_OK);
  assert_int_equal(hf_scene_run(sc, with, NULL, NULL, NULL, NULL), HF_OK);
  hf_scene_destroy(&sc);
  assert_int_equal(access(p, F_OK), -1);
  rm_rf(dir);
}

/* The step callback: once per accepted step, with the step's end; > 0 stops there. */
typedef struct step_count {
  size_t calls, stop_at;
  double last_t;
} step_count;

static int count_steps(hf_stepper *st, double t, void *ud) {
  step_count *c = ud;
  c->calls++;
  assert_true(t > c->last_t);
  c->last_t = t;
  assert_int_equal(hf_stepper_num_steps(st), c->calls);
  return c->stop_at && c->calls == c->stop_at ? 1 : 0;
}

static void test_step_callback_and_extra(void **state) {
  (void)state;
  run a;
  make_run(&a, "rp", "ros34pw2", "");
  step_count c = {0, 0, -1.0};
  assert_int_equal(hf_stepper_set_step_callback(a.st, count_steps, &c), HF_OK);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(a.st, &t, 20.0, 0.5, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(a.st), HF_STOP_TEND);
  assert_int_equal(c.calls, hf_stepper_num_steps(a.st));
  assert_true(c.last_t == 20.0);
  /* stopping: at the end of the 3rd further step, a clean state */
  const size_t before = c.calls;
  c.stop_at = before + 3;
  assert_int_equal(hf_stepper_integrate(a.st, &t, 40.0, 0.5, NULL, NULL), HF_OK);
  assert_int_equal(hf_stepper_stop_reason(a.st), HF_STOP_CALLBACK);
  assert_int_equal(c.calls, before + 3);
  assert_true(t == c.last_t && t < 40.0);
  /* the caller's bytes round-trip; a too small buffer changes nothing */
  char dir[64], ck[128];
  tmp_dir(dir, sizeof dir);
  snprintf(ck, sizeof ck, "%s/ck", dir);
  const unsigned char mine[5] = {1, 2, 3, 4, 5};
  assert_int_equal(hf_stepper_save_checkpoint_extra(a.st, t, ck, mine, sizeof mine), HF_OK);
  unsigned char back[8] = {0};
  size_t ne = 0;
  double t2 = -1.0;
  assert_int_equal(hf_stepper_load_checkpoint_extra(a.st, &t2, ck, back, 4, &ne), HF_EDIM);
  assert_int_equal(ne, 5);
  assert_true(t2 == -1.0);
  assert_int_equal(hf_stepper_load_checkpoint_extra(a.st, &t2, ck, back, sizeof back, &ne), HF_OK);
  assert_int_equal(ne, 5);
  assert_memory_equal(back, mine, 5);
  assert_true(t2 == t);
  /* the plain load skips them; the extra load of a plain checkpoint has none */
  assert_int_equal(hf_stepper_load_checkpoint(a.st, &t2, ck), HF_OK);
  assert_int_equal(hf_stepper_save_checkpoint(a.st, t, ck), HF_OK);
  assert_int_equal(hf_stepper_load_checkpoint_extra(a.st, &t2, ck, NULL, 0, &ne), HF_OK);
  assert_int_equal(ne, 0);
  free_run(&a);
  rm_rf(dir);
}

/* A progress callback that raises the interrupt flag after some steps, as a
 * signal handler would between two steps. */
typedef struct raise_flag {
  volatile sig_atomic_t *flag;
  size_t after, seen;
} raise_flag;

static int raise_after(const hf_run_status *s, void *ud) {
  raise_flag *r = ud;
  assert_int_equal(s->struct_size, sizeof(hf_run_status));
  assert_true(s->t >= s->t_start && s->t <= s->t_end && s->beads == 8);
  r->seen++;
  if (s->steps >= r->after) *r->flag = 15;
  return 0;
}

static void test_scene_run_checked(void **state) {
  (void)state;
  char dir[64], full[128], part[128], other[160];
  tmp_dir(dir, sizeof dir);
  snprintf(full, sizeof full, "%s/full", dir);
  snprintf(part, sizeof part, "%s/part", dir);
  hf_scene *sc;
  scene_for(&sc, "30");
  double rows, bytes;
  assert_int_equal(hf_scene_planned_output(sc, &rows, &bytes), HF_OK);
  assert_true(rows == 62.0); /* t = 0, 0.5, ..., 30 and a stop row */
  assert_true(bytes > 62.0 * 21 * 8 && bytes < 62.0 * (21 * 20 + 8 * 100 + 100));
  assert_int_equal(hf_scene_run_checked(sc, full, HF_OUTPUT_REFUSE, NULL, NULL, NULL, NULL, NULL), HF_OK);
  /* a previous run: refused, its files unchanged */
  char csv[200];
  snprintf(csv, sizeof csv, "%s/observables.csv", full);
  const long n0 = file_size(csv);
  assert_int_equal(hf_scene_run_checked(sc, full, HF_OUTPUT_REFUSE, NULL, NULL, NULL, NULL, NULL), HF_EEXIST);
  const char *msg;
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "observables.csv"));
  assert_non_null(strstr(msg, "checkpoint"));
  assert_int_equal(file_size(csv), n0);
  /* overwrite: only the run's files go */
  snprintf(other, sizeof other, "%s/notes.txt", full);
  FILE *f = fopen(other, "w");
  assert_non_null(f);
  fclose(f);
  assert_int_equal(hf_scene_run_checked(sc, full, HF_OUTPUT_OVERWRITE, NULL, NULL, NULL, NULL, NULL), HF_OK);
  assert_int_equal(access(other, F_OK), 0);
  assert_int_equal(file_size(csv), n0);
  /* interrupted after 20 steps: a clean stop with run.txt, final.scene and a checkpoint there */
  volatile sig_atomic_t flag = 0;
  raise_flag r = {&flag, 20, 0};
  double tf = 0;
  int stop = 0;
  assert_int_equal(hf_scene_run_checked(sc, part, HF_OUTPUT_REFUSE, &flag, raise_after, &r, &tf, &stop), HF_OK);
  assert_int_equal(stop, HF_STOP_CALLBACK);
  assert_true(tf > 0.0 && tf < 30.0);
  char *txt = run_txt(part);
  assert_non_null(strstr(txt, "\nstop_reason = signal\n"));
  assert_non_null(strstr(txt, "\ninterrupt = 15\n"));
  free(txt);
  run a;
  make_run(&a, "rp", "ros34pw2", "rtol = 1e-7\natol = 1e-9\n");
  char ck[200];
  snprintf(ck, sizeof ck, "%s/checkpoint", part);
  double tck = -1.0;
  assert_int_equal(hf_stepper_load_checkpoint(a.st, &tck, ck), HF_OK);
  assert_true(tck == tf);
  free_run(&a);
  /* resumed: the files of the uninterrupted run */
  flag = 0;
  assert_int_equal(hf_scene_run_checked(sc, part, HF_OUTPUT_RESUME, &flag, NULL, NULL, &tf, &stop), HF_OK);
  assert_int_equal(stop, HF_STOP_TEND);
  expect_same_file(full, part, "observables.csv");
  expect_same_file(full, part, "trajectory.xyz");
  expect_same_file(full, part, "final.scene");
  /* a flag raised before the first step: no step, the record written */
  char early[160];
  snprintf(early, sizeof early, "%s/early", dir);
  flag = 2;
  assert_int_equal(hf_scene_run_checked(sc, early, HF_OUTPUT_REFUSE, &flag, NULL, NULL, &tf, &stop), HF_OK);
  assert_int_equal(stop, HF_STOP_CALLBACK);
  assert_true(tf == 0.0);
  txt = run_txt(early);
  assert_non_null(strstr(txt, "\nstop_reason = signal\n"));
  assert_non_null(strstr(txt, "\nsteps = 0\n"));
  free(txt);
  /* output too large: refused unless allowed */
  assert_int_equal(hf_scene_set(sc, "dt_out", "1e-9"), HF_OK);
  snprintf(other, sizeof other, "%s/big", dir);
  assert_int_equal(hf_scene_run_checked(sc, other, HF_OUTPUT_REFUSE, NULL, NULL, NULL, NULL, NULL), HF_ENOSPC);
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "3e+10 rows"));
  hf_scene_destroy(&sc);
  rm_rf(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_step_callback_and_extra),
      cmocka_unit_test(test_scene_run_checked),
      cmocka_unit_test(test_dopri5_rp),
      cmocka_unit_test(test_dopri5_multipole),
      cmocka_unit_test(test_ros34pw2_rp),
      cmocka_unit_test(test_ros34pw2_multipole),
      cmocka_unit_test(test_rk4_rp),
      cmocka_unit_test(test_rk4_multipole),
      cmocka_unit_test(test_dopri5_event),
      cmocka_unit_test(test_bad_files),
      cmocka_unit_test(test_overwrite),
      cmocka_unit_test(test_scene_resume),
      cmocka_unit_test(test_scene_checkpoints_inert),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
