/* The printed numbers of the C examples (examples/c), against independent
 * values: at t = 0 the geometry of the scenes computed here by hand; later
 * times against the same physics built through another API path (the scene
 * files through hf_scene_*) and integrated at a tolerance 1e5 x tighter. The
 * tolerances are 10 x the measured differences (the printed digits).
 * Usage: test_example_outputs paper_scenes|single_fiber. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "test_util.h"

#define DEG (T_PI / 180.0)

/* The example's stdout, lines into buf. */
static void run_example(const char *cmd, char *buf, size_t len) {
  FILE *p = popen(cmd, "r");
  assert_non_null(p);
  const size_t n = fread(buf, 1, len - 1, p);
  buf[n] = '\0';
  assert_int_equal(pclose(p), 0);
}

/* A scene built from text, integrated with dopri5 at rtol 1e-12 to t_end
 * (observer every dt_out, may be NULL); returns the system, the caller destroys it. */
typedef struct ref_run {
  hf_scene *sc;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
} ref_run;

static void ref_start(ref_run *r, const char *text, const char *mobility) {
  memset(r, 0, sizeof *r);
  assert_int_equal(hf_scene_create(&r->sc), HF_OK);
  assert_int_equal(hf_scene_parse_string(r->sc, text, "reference"), HF_OK);
  assert_int_equal(hf_scene_set(r->sc, "mobility", mobility), HF_OK);
  assert_int_equal(hf_scene_set(r->sc, "stepper", "dopri5"), HF_OK);
  assert_int_equal(hf_scene_set(r->sc, "rtol", "1e-12"), HF_OK);
  assert_int_equal(hf_scene_set(r->sc, "atol", "1e-14"), HF_OK);
  assert_int_equal(hf_scene_build_system(r->sc, &r->sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(r->sc, &r->mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(r->sc, r->sys, r->mob, &r->st), HF_OK);
}

static void ref_end(ref_run *r) {
  hf_stepper_destroy(&r->st);
  hf_mobility_destroy(&r->mob);
  hf_system_destroy(&r->sys);
  hf_scene_destroy(&r->sc);
}

static char *read_file(const char *path) {
  FILE *f = fopen(path, "r");
  assert_non_null(f);
  static char buf[8192];
  const size_t n = fread(buf, 1, sizeof buf - 1, f);
  buf[n] = '\0';
  fclose(f);
  return buf;
}

/* ---- paper_scenes ---- */

typedef struct obs {
  double dH, dZ, dtheta, thetat1, dend;
} obs;

/* The rows "S1 t dH dZ dtheta thetat1 dend" of the example's output. */
static void parse_scenes(const char *out, obs o[4], double t[4]) {
  for (int s = 0; s < 4; s++) {
    char tag[8];
    snprintf(tag, sizeof tag, "\nS%d ", s + 1);
    const char *p = strstr(out, tag);
    assert_non_null(p);
    assert_int_equal(sscanf(p + 4, "%lf %lf %lf %lf %lf %lf", &t[s], &o[s].dH, &o[s].dZ, &o[s].dtheta, &o[s].thetat1,
                            &o[s].dend),
                     6);
  }
}

/* The scenes' initial condition (model.md §4: fiber 1 at the origin, fiber 2
 * displaced by d; angles in degrees), as in the scene files. */
static const double scene_d[4][3] = {{0, -4, 0}, {0.6, 3.3, 0.05}, {-5.5, -2.6, 1.0}, {-4.7, -4.8, 3.0}};
static const double scene_ang[4][4] = {{110, 0, 110, 0}, {105, 0, 119, -45}, {139, 0, 41, 31}, {149, 0, 51, 32}};

/* By hand: beads at c + (k - 1.5) l0 u, u = (sin th cos ph, sin th sin ph, cos th). */
static obs geometry(int s) {
  double b[2][4][3];
  for (int f = 0; f < 2; f++) {
    const double th = scene_ang[s][2 * f] * DEG, ph = scene_ang[s][2 * f + 1] * DEG;
    const double u[3] = {sin(th) * cos(ph), sin(th) * sin(ph), cos(th)};
    for (int k = 0; k < 4; k++)
      for (int a = 0; a < 3; a++) b[f][k][a] = (f ? scene_d[s][a] : 0.0) + (k - 1.5) * 1.01 * u[a];
  }
  obs o;
  const double *d = scene_d[s];
  o.dH = hypot(d[0], d[1]);
  o.dZ = -d[2];
  o.dtheta = scene_ang[s][0] - scene_ang[s][2];
  const double *v1 = (const double[3]){b[0][3][0] - b[0][0][0], 0, b[0][3][2] - b[0][0][2]};
  o.thetat1 = fmod(atan2(v1[0], v1[2]) + T_PI, T_PI) / DEG;
  o.dend = INFINITY;
  for (int i = 0; i < 4; i += 3)
    for (int j = 0; j < 4; j += 3) {
      double r2 = 0;
      for (int a = 0; a < 3; a++) r2 += pow(b[0][i][a] - b[1][j][a], 2);
      o.dend = fmin(o.dend, sqrt(r2));
    }
  return o;
}

static void check_obs(const obs *got, const obs *want, double tol_len, double tol_deg, const char *what) {
  const double e[5] = {fabs(got->dH - want->dH), fabs(got->dZ - want->dZ), fabs(got->dtheta - want->dtheta),
                       fabs(got->thetat1 - want->thetat1), fabs(got->dend - want->dend)};
  printf("%s: |dH| %.1e |dZ| %.1e |dtheta| %.1e |thetat1| %.1e |dend| %.1e\n", what, e[0], e[1], e[2], e[3], e[4]);
  assert_true(e[0] <= tol_len && e[1] <= tol_len && e[4] <= tol_len);
  assert_true(e[2] <= tol_deg && e[3] <= tol_deg);
}

static void test_paper_scenes(void **state) {
  (void)state;
  static char out[8192];
  obs o[4];
  double t[4];
  /* t = 0: the geometry, to the printed digits (5 decimals; angles 4) */
  run_example(EXAMPLE_PAPER_SCENES " initial", out, sizeof out);
  parse_scenes(out, o, t);
  for (int s = 0; s < 4; s++) {
    const obs g = geometry(s);
    assert_true(t[s] == 0.0);
    check_obs(&o[s], &g, 5e-6, 5e-5, "t = 0 against the geometry");
  }
  /* t = 100 under Rotne-Prager: the scene files at rtol 1e-12 */
  run_example(EXAMPLE_PAPER_SCENES, out, sizeof out);
  parse_scenes(out, o, t);
  for (int s = 0; s < 4; s++) {
    char path[1024];
    snprintf(path, sizeof path, "%s/examples/scenes/S%d.scene", HF_SOURCE_DIR, s + 1);
    ref_run r;
    ref_start(&r, read_file(path), "rp");
    double tt = 0.0;
    assert_int_equal(hf_stepper_integrate(r.st, &tt, 100.0, 0.0, NULL, NULL), HF_OK);
    obs w;
    assert_int_equal(hf_pair_separation(r.sys, 0, 1, &w.dH, &w.dZ, &w.dtheta), HF_OK);
    assert_int_equal(hf_fiber_theta_tilde(r.sys, 0, &w.thetat1), HF_OK);
    assert_int_equal(hf_pair_end_distance(r.sys, 0, 1, &w.dend), HF_OK);
    w.dtheta /= DEG;
    w.thetat1 /= DEG;
    assert_true(t[s] == 100.0);
    /* measured: <= 5e-6 (the printed digits) in lengths, <= 5e-5 deg in angles */
    check_obs(&o[s], &w, 5e-5, 5e-4, "t = 100 against the scene file at rtol 1e-12");
    ref_end(&r);
  }
  /* S1 is symmetric: the fibers stay level and parallel */
  assert_true(fabs(o[0].dZ) <= 5e-6 && fabs(o[0].dtheta) <= 5e-5);
}

/* ---- single_fiber ---- */

static const char single_scene[] =
    "radius = 0.5\nviscosity = 0.3183098861837907\nbead_weight = 0.25\nk = 14.544\nA = 0.91809\n"
    "l0 = 1.01\nstretching = fene\nfiber 4 0 0 0 110 0\n";

typedef struct row {
  double t, c[3], theta;
} row;

typedef struct rows {
  row r[16];
  int n;
} rows;

static int record(const hf_system *sys, double t, size_t k, void *ud) {
  (void)k;
  rows *rs = ud;
  if (rs->n >= 16) return 0;
  row *w = &rs->r[rs->n++];
  double phi;
  w->t = t;
  hf_fiber_centre(sys, 0, w->c);
  hf_fiber_angles(sys, 0, &w->theta, &phi);
  w->theta /= DEG;
  return 0;
}

static void test_single_fiber(void **state) {
  (void)state;
  static char out[8192];
  run_example(EXAMPLE_SINGLE_FIBER, out, sizeof out);
  rows got = {.n = 0};
  const char *p = strchr(out, '\n'); /* after the header */
  assert_non_null(p);
  while (got.n < 16) {
    row *w = &got.r[got.n];
    if (sscanf(p + 1, "%lf %lf %lf %lf %lf", &w->t, &w->c[0], &w->c[1], &w->c[2], &w->theta) != 5) break;
    got.n++;
    p = strchr(p + 1, '\n');
    if (p == NULL) break;
  }
  assert_int_equal(got.n, 11); /* t = 0, 20, ..., 200 */
  ref_run r;
  ref_start(&r, single_scene, "rp");
  rows want = {.n = 0};
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(r.st, &t, 200.0, 20.0, record, &want), HF_OK);
  ref_end(&r);
  assert_int_equal(want.n, 11);
  double emax = 0.0, amax = 0.0;
  for (int k = 0; k < 11; k++) {
    assert_true(fabs(got.r[k].t - want.r[k].t) < 1e-9);
    for (int a = 0; a < 3; a++) emax = fmax(emax, fabs(got.r[k].c[a] - want.r[k].c[a]));
    amax = fmax(amax, fabs(got.r[k].theta - want.r[k].theta));
  }
  printf("single fiber against the scene path at rtol 1e-12: centre %.1e d, theta %.1e deg\n", emax, amax);
  /* measured: within the printed digits (5e-7 d, 5e-5 deg) */
  assert_true(emax <= 5e-6);
  assert_true(amax <= 5e-4);
  /* t = 0: the fiber as built, centre at the origin, theta 110 deg */
  assert_true(got.r[0].t == 0.0 && got.r[0].c[0] == 0.0 && got.r[0].c[1] == 0.0 && got.r[0].c[2] == 0.0);
  assert_true(fabs(got.r[0].theta - 110.0) <= 5e-5);
}

int main(int argc, char **argv) {
  const struct CMUnitTest paper[] = {cmocka_unit_test(test_paper_scenes)};
  const struct CMUnitTest single[] = {cmocka_unit_test(test_single_fiber)};
  if (argc > 1 && strcmp(argv[1], "paper_scenes") == 0) return cmocka_run_group_tests(paper, NULL, NULL);
  if (argc > 1 && strcmp(argv[1], "single_fiber") == 0) return cmocka_run_group_tests(single, NULL, NULL);
  fprintf(stderr, "usage: test_example_outputs paper_scenes|single_fiber\n");
  return 2;
}
