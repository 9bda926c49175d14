/* Stability suite with the multipole mobility (L = 3, lubrication): cases 6,
 * 8, 9 and 12 of the issue. Run without arguments (ctest label `stability`)
 * each case is shortened to fit CI; with the argument --long (label
 * `stability-long`, registered with -DHF_LONG_TESTS=ON) it runs at full
 * length. Every case checks that the run ends as expected, that positions stay
 * finite and every bond inside its window, and prints how its result converges
 * as the tolerance is tightened.
 *   6  two fibers whose end beads start 1e-4 d apart: beads never overlap;
 *   8  S1 keeps its mirror symmetry (dZ = 0, theta1 = theta2) to 1e-9;
 *   9  fibers 1000 d apart drift by the partner's Stokeslet, 1.25e-4 d/tau;
 *   12 S3's long run: in the paper's model (no repulsion) it stops at the gap
 *      floor (HF_STOP_GAP_FLOOR), with the contact repulsion of S3's long run
 *      (force 1, range 5e-4) the gaps stay bounded below (and, long, it
 *      reaches the stop distance 1.005 d). CI starts from tests/data/S3_t3300.scene. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hydrofiber.h"
#include "test_util.h"

#define L0 1.01
#define DELTA 0.01
#define MAXB 8

static int long_run = 0; /* --long: the full-length versions */

/* CPU seconds (the reported run times; the machines running CI are shared) */
static double wall(void) { return (double)clock() / CLOCKS_PER_SEC; }

/* Smallest surface gap between beads that are not bonded neighbours. */
static double min_gap(const hf_system *sys) {
  const double *x = hf_system_positions(sys);
  const size_t n = hf_system_num_beads(sys);
  double best = INFINITY;
  for (size_t f = 0; f < hf_system_num_fibers(sys); f++) {
    size_t first, count;
    hf_system_fiber_range(sys, f, &first, &count);
    for (size_t i = first; i < first + count; i++)
      for (size_t j = i + 1; j < n; j++) {
        if (j == i + 1 && j < first + count) continue;
        double d = 0.0;
        for (int a = 0; a < 3; a++) d += (x[3 * i + a] - x[3 * j + a]) * (x[3 * i + a] - x[3 * j + a]);
        best = fmin(best, sqrt(d) - 2.0 * hf_system_radius(sys));
      }
  }
  return best;
}

/* Largest |l - l0| / delta over all bonds; all positions finite. */
static double max_bond(const hf_system *sys) {
  const double *x = hf_system_positions(sys);
  for (size_t i = 0; i < 3 * hf_system_num_beads(sys); i++) assert_true(isfinite(x[i]));
  double mb = 0.0;
  for (size_t f = 0; f < hf_system_num_fibers(sys); f++) {
    size_t first, count;
    hf_system_fiber_range(sys, f, &first, &count);
    for (size_t n = first; n + 1 < first + count; n++) {
      double l = 0.0;
      for (int a = 0; a < 3; a++) l += (x[3 * (n + 1) + a] - x[3 * n + a]) * (x[3 * (n + 1) + a] - x[3 * n + a]);
      mb = fmax(mb, fabs(sqrt(l) - L0) / DELTA);
    }
  }
  return mb;
}

static double max_diff(const double *a, const double *b, size_t n) {
  double e = 0.0;
  for (size_t i = 0; i < n; i++) e = fmax(e, fabs(a[i] - b[i]));
  return e;
}

static hf_mobility *multipole(void) {
  hf_mobility *mob;
  assert_int_equal(hf_mobility_create(&mob, "multipole", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_mobility_set_order(mob, 3), HF_OK);
  assert_int_equal(hf_mobility_set_lubrication(mob, 1), HF_OK);
  return mob;
}

/* Errors e1, e2 (looser, tighter tolerance) against a reference: they must fall. */
static void check_falls(const char *what, double e1, double e2) {
  if (!(e2 < 0.3 * e1)) fail_msg("%s: no convergence with the tolerance (%.3g then %.3g)", what, e1, e2);
}

/* ---- case 6: end beads 1e-4 d apart ---- */

typedef struct run6 {
  double x[3 * MAXB];
  double gmin, bond;
  size_t steps;
  double secs;
} run6;

/* Fiber 1 as S1's (theta 110 deg, phi 0); fiber 2 starts at a point 1 + 1e-4
 * from fiber 1's last bead, above and to the side of it (direction
 * (0, 0.6, 0.8)), and points away (theta 60 deg, phi 90 deg). The gap first
 * shrinks (to 4.7e-5 d at 30 tau), then the fibers roll apart and fiber 2's
 * other beads pass fiber 1's (gaps 5e-3 d near 150 tau). */
static hf_system *touching_ends(double gap) {
  hf_system *sys;
  const double c1[3] = {0, 0, 0}, th1 = 110 * T_PI / 180, th2 = 60 * T_PI / 180, ph2 = 90 * T_PI / 180;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_straight_fiber(sys, c1, th1, 0.0, 4, L0), HF_OK);
  const double *x1 = hf_system_positions(sys);
  const double n[3] = {0, 0.6, 0.8}, u[3] = {sin(th2) * cos(ph2), sin(th2) * sin(ph2), cos(th2)};
  double x2[12];
  for (int b = 0; b < 4; b++)
    for (int a = 0; a < 3; a++) x2[3 * b + a] = x1[9 + a] + (1.0 + gap) * n[a] + b * L0 * u[a];
  assert_int_equal(hf_system_add_fiber(sys, 4, x2), HF_OK);
  t_paper_material(sys);
  return sys;
}

static run6 case6_run(double rtol, double T) {
  hf_system *sys = touching_ends(1e-4);
  hf_mobility *mob = multipole();
  hf_stepper *st;
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_tolerances(st, rtol, 1e-2 * rtol), HF_OK);
  run6 r;
  memset(&r, 0, sizeof r);
  r.gmin = min_gap(sys);
  assert_close(r.gmin, 1e-4, 1e-12);
  const double w0 = wall();
  double t = 0.0;
  /* step by step: the gap after every accepted step */
  while (t < T) {
    int rc = hf_stepper_step(st, &t, T);
    if (rc != HF_OK) {
      const char *msg;
      hf_stepper_last_error(st, &msg);
      fail_msg("case 6 (rtol %g): step failed at t = %g: %s", rtol, t, msg);
    }
    const double g = min_gap(sys);
    if (!(g > 0.0)) fail_msg("case 6 (rtol %g): beads overlap at t = %g (gap %.3g)", rtol, t, g);
    r.gmin = fmin(r.gmin, g);
    r.bond = fmax(r.bond, max_bond(sys));
  }
  r.secs = wall() - w0;
  r.steps = hf_stepper_num_steps(st);
  memcpy(r.x, hf_system_positions(sys), sizeof r.x);
  assert_true(r.bond < 1.0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return r;
}

static void test_case6_touching_ends(void **state) {
  (void)state;
  const double T = long_run ? 150.0 : 20.0;
  const double tol[3] = {1e-5, 1e-7, 1e-9};
  run6 r[3];
  for (int i = 0; i < 3; i++) {
    r[i] = case6_run(tol[i], T);
    print_message("case 6, T = %g: rtol %.0e: %zu steps, %.2f s CPU, smallest gap %.4g d, max bond %.3g of the window\n",
                  T, tol[i], r[i].steps, r[i].secs, r[i].gmin, r[i].bond);
  }
  const double e1 = max_diff(r[0].x, r[2].x, 3 * MAXB), e2 = max_diff(r[1].x, r[2].x, 3 * MAXB);
  print_message("case 6: position errors against rtol 1e-9: %.3g (rtol 1e-5), %.3g (rtol 1e-7); "
                "smallest gaps %.6g, %.6g, %.6g\n",
                e1, e2, r[0].gmin, r[1].gmin, r[2].gmin);
  check_falls("case 6", e1, e2);
}

/* ---- case 8: S1's mirror symmetry ---- */

typedef struct sym {
  double dz, dth, bond;
} sym;

static int watch(const hf_system *sys, double t, size_t k, void *ud) {
  (void)t;
  (void)k;
  sym *s = ud;
  double dZ, dth;
  if (hf_pair_separation(sys, 0, 1, NULL, &dZ, &dth) == HF_OK) {
    s->dz = fmax(s->dz, fabs(dZ));
    s->dth = fmax(s->dth, fabs(dth));
  }
  s->bond = fmax(s->bond, max_bond(sys));
  return 0;
}

static void test_case8_s1_symmetry(void **state) {
  (void)state;
  const double T = long_run ? 4000.0 : 200.0;
  const double tol[3] = {1e-6, 1e-8, 1e-10};
  double x[3][3 * MAXB];
  for (int i = 0; i < 3; i++) {
    hf_system *sys = t_paper_pair(-4.0, 110.0);
    hf_mobility *mob = multipole();
    hf_stepper *st;
    assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
    assert_int_equal(hf_stepper_set_tolerances(st, tol[i], 1e-2 * tol[i]), HF_OK);
    sym s = {0, 0, 0};
    double t = 0;
    const double w0 = wall();
    assert_int_equal(hf_stepper_integrate(st, &t, T, 10.0, watch, &s), HF_OK);
    assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_TEND);
    double c[3];
    hf_fiber_centre(sys, 0, c);
    print_message("case 8, S1 over %g tau, rtol %.0e: %zu steps, %.2f s CPU, |dZ| <= %.3g, |dtheta| <= %.3g rad, "
                  "max bond %.3g, fell %.2f d\n",
                  T, tol[i], hf_stepper_num_steps(st), wall() - w0, s.dz, s.dth, s.bond, -c[2]);
    assert_true(s.bond < 1.0);
    /* the symmetry is the claim at the tolerances of the paper's runs */
    if (i > 0 && !(s.dz <= 1e-9 && s.dth <= 1e-9))
      fail_msg("S1 symmetry over %g tau at rtol %g: |dZ| %.3g, |dtheta| %.3g", T, tol[i], s.dz, s.dth);
    memcpy(x[i], hf_system_positions(sys), sizeof x[i]);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  const double e1 = max_diff(x[0], x[2], 3 * MAXB), e2 = max_diff(x[1], x[2], 3 * MAXB);
  print_message("case 8: position errors at %g tau against rtol 1e-10: %.3g (rtol 1e-6), %.3g (rtol 1e-8)\n", T, e1,
                e2);
  check_falls("case 8", e1, e2);
}

/* ---- case 9: fibers 1000 d apart ---- */

static double fall_of_fiber1(double dy, double T, double rtol, size_t *steps) {
  hf_system *sys = t_paper_pair(dy, 110.0);
  hf_mobility *mob = multipole();
  hf_stepper *st;
  assert_int_equal(hf_stepper_create(&st, "dopri5", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_tolerances(st, rtol, 1e-2 * rtol), HF_OK);
  double t = 0;
  assert_int_equal(hf_stepper_integrate(st, &t, T, 0.0, NULL, NULL), HF_OK);
  assert_true(max_bond(sys) < 1.0);
  double c[3];
  hf_fiber_centre(sys, 0, c);
  *steps = hf_stepper_num_steps(st);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return c[2];
}

/* The partner's Stokeslet F/(8 pi eta r) = 1/(8 * 1000) d/tau downwards (F =
 * N m g = 1, pi eta = 1, r perpendicular to F). */
static void test_case9_far_apart(void **state) {
  (void)state;
  const double T = long_run ? 1500.0 : 300.0, drift = -1.0 / 8000.0 * T;
  const double tol[2] = {1e-6, 1e-8};
  double extra[2], alone[2];
  for (int i = 0; i < 2; i++) {
    size_t n1, n2;
    const double w0 = wall();
    const double zp = fall_of_fiber1(1000.0, T, tol[i], &n1), za = fall_of_fiber1(0.0, T, tol[i], &n2);
    extra[i] = zp - za;
    alone[i] = za;
    print_message("case 9, %g tau, rtol %.0e: fell %.6f d alone, extra fall with the partner %.6g d "
                  "(Stokeslet %.6g d, deviation %.3g d); %zu + %zu steps, %.2f s CPU\n",
                  T, tol[i], -za, extra[i], drift, extra[i] - drift, n1, n2, wall() - w0);
  }
  print_message("case 9: from rtol 1e-6 to 1e-8 the fall alone changes by %.3g d, the extra fall by %.3g d\n",
                fabs(alone[1] - alone[0]), fabs(extra[1] - extra[0]));
  if (!(fabs(extra[1] - drift) <= 0.02 * fabs(drift)))
    fail_msg("far pair: extra fall %.6g d, Stokeslet drift %.6g d", extra[1], drift);
  assert_true(fabs(extra[1] - extra[0]) <= 0.01 * fabs(drift));
}

/* ---- case 12: S3's long run ---- */

typedef struct s3run {
  int rc, stop;
  double t, gmin, bond, secs, dend;
  size_t steps, rejected, gi, gj;
  double x[3 * MAXB];
  double t_out, g_out, x_out[3 * MAXB]; /* at the last regular output time */
} s3run;

typedef struct s3watch {
  double gmin, bond, dt_out;
  double t_out, g_out, x_out[3 * MAXB];
} s3watch;

static int s3_obs(const hf_system *sys, double t, size_t k, void *ud) {
  s3watch *w = ud;
  const double g = min_gap(sys);
  w->gmin = fmin(w->gmin, g);
  w->bond = fmax(w->bond, max_bond(sys));
  if (t == (double)k * w->dt_out) { /* not the extra call at a stop between outputs */
    w->t_out = t;
    w->g_out = g;
    memcpy(w->x_out, hf_system_positions(sys), sizeof w->x_out);
  }
  return 0;
}

/* Run S3 from `scene` (NULL: tests/data/S3_t3300.scene) with the settings kv
 * (key, value, ..., NULL) to t_end, observing every dt_out. */
static s3run s3(const char *scene, const char *const *kv, double t_end, double dt_out) {
  hf_scene *sc;
  char path[4096];
  snprintf(path, sizeof path, "%s/%s", HF_SOURCE_DIR, scene ? scene : "tests/data/S3_t3300.scene");
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  if (hf_scene_load_file(sc, path) != HF_OK) {
    const char *m;
    hf_scene_last_error(sc, &m);
    fail_msg("%s", m);
  }
  assert_int_equal(hf_scene_set(sc, "stop_dend", "1.005"), HF_OK);
  for (size_t i = 0; kv[i]; i += 2) assert_int_equal(hf_scene_set(sc, kv[i], kv[i + 1]), HF_OK);
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_scene_build_system(sc, &sys), HF_OK);
  assert_int_equal(hf_scene_build_mobility(sc, &mob), HF_OK);
  assert_int_equal(hf_scene_build_stepper(sc, sys, mob, &st), HF_OK);
  char buf[64];
  assert_int_equal(hf_scene_get(sc, "t_start", buf, sizeof buf), HF_OK);
  s3run r;
  memset(&r, 0, sizeof r);
  r.t = atof(buf);
  s3watch w;
  memset(&w, 0, sizeof w);
  w.gmin = min_gap(sys);
  w.bond = max_bond(sys);
  w.dt_out = dt_out;
  const double w0 = wall();
  r.rc = hf_stepper_integrate(st, &r.t, t_end, dt_out, s3_obs, &w);
  r.secs = wall() - w0;
  r.stop = hf_stepper_stop_reason(st);
  r.steps = hf_stepper_num_steps(st);
  r.rejected = hf_stepper_num_rejected(st);
  r.gmin = fmin(w.gmin, min_gap(sys));
  r.bond = fmax(w.bond, max_bond(sys));
  hf_pair_end_distance(sys, 0, 1, &r.dend);
  memcpy(r.x, hf_system_positions(sys), sizeof r.x);
  r.t_out = w.t_out;
  r.g_out = w.g_out;
  memcpy(r.x_out, w.x_out, sizeof r.x_out);
  const char *msg = "";
  if (r.rc != HF_OK) hf_stepper_last_error(st, &msg);
  if (r.stop == HF_STOP_GAP_FLOOR) hf_stepper_gap_stop(st, &r.gi, &r.gj, NULL, NULL, &msg);
  print_message("  %s: t = %.6f, stop reason %d, %zu steps (%zu rejected), %.2f s CPU, smallest gap %.4g d, "
                "dend %.6f, max bond %.3g%s%s\n",
                scene ? scene : "S3_t3300", r.t, r.stop, r.steps, r.rejected, r.secs, r.gmin, r.dend, r.bond,
                msg[0] ? ": " : "", msg);
  assert_true(r.bond < 1.0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  hf_scene_destroy(&sc);
  return r;
}

/* (a) the paper's model: the run stops at the gap floor, between bead 1 of
 * fiber 1 and bead 2 of fiber 2; the state at the last output time before the
 * stop converges with the tolerance (the stop time itself is that of the first
 * accepted step below the floor: it converges only as fast as the steps shrink).
 * CI: floor 1e-8 (reached ~120 tau after the start); long: the default floor
 * 1e-10, from the data file and from S3's start. */
static void test_case12_gap_floor(void **state) {
  (void)state;
  const char *floor_ = long_run ? "1e-10" : "1e-8";
  /* rtol 1e-6 and 1e-7 stop 0.17 tau late (the approach to contact amplifies
   * their errors); from 1e-8 on the stop time converges */
  const char *tols[3] = {"1e-7", "1e-8", "1e-9"};
  s3run r[3];
  for (int i = 0; i < 3; i++) {
    const char *kv[] = {"gap_floor", floor_, "rtol", tols[i], NULL};
    print_message("case 12a, gap floor %s, rtol %s:\n", floor_, tols[i]);
    r[i] = s3(NULL, kv, 30000.0, 10.0);
    assert_int_equal(r[i].rc, HF_OK);
    assert_int_equal(r[i].stop, HF_STOP_GAP_FLOOR);
    assert_int_equal(r[i].gi, 0);
    assert_int_equal(r[i].gj, 5);
    assert_true(r[i].gmin > 0.0 && r[i].gmin < atof(floor_));
    assert_true(r[i].t > 3400.0 && r[i].t < 3460.0);
  }
  print_message("case 12a: stop times %.6f, %.6f, %.6f (rtol 1e-7, 1e-8, 1e-9)\n", r[0].t, r[1].t, r[2].t);
  for (int i = 0; i < 2; i++) assert_true(r[i].t_out == r[2].t_out && r[2].t_out > 3400.0);
  const double e1 = max_diff(r[0].x_out, r[2].x_out, 3 * MAXB), e2 = max_diff(r[1].x_out, r[2].x_out, 3 * MAXB);
  print_message("case 12a: at t = %g: gaps %.6g, %.6g, %.6g d; position errors against rtol 1e-9: %.3g (rtol 1e-7), "
                "%.3g (rtol 1e-8)\n",
                r[2].t_out, r[0].g_out, r[1].g_out, r[2].g_out, e1, e2);
  check_falls("case 12a", e1, e2);
  if (long_run) {
    const char *kv[] = {"t_end", "30000", "stepper", "dopri5", "rtol", "1e-8", "atol", "1e-10", NULL};
    print_message("case 12a from S3's start (examples/scenes/S3.scene, dopri5, rtol 1e-8, default floor):\n");
    const s3run f = s3("examples/scenes/S3.scene", kv, 30000.0, 10.0);
    assert_int_equal(f.rc, HF_OK);
    assert_int_equal(f.stop, HF_STOP_GAP_FLOOR);
  }
}

/* (b) with the contact repulsion: the gaps stay bounded below. CI: 200 tau
 * from the data file (past t = 3437, where (a) reaches 1e-10); long: on to the
 * stop distance 1.005 d. */
static void test_case12_repulsion(void **state) {
  (void)state;
  const double t_end = long_run ? 30000.0 : 3500.0;
  const char *tols[3] = {"1e-6", "1e-7", "1e-9"};
  s3run r[3];
  for (int i = long_run ? 2 : 0; i < 3; i++) {
    /* long: once, at the scene's rtol 1e-8 */
    const char *kv[] = {"repulsion_force", "1", "repulsion_range", "5e-4", "rtol", long_run ? "1e-8" : tols[i], NULL};
    print_message("case 12b, repulsion, rtol %s:\n", long_run ? "1e-8" : tols[i]);
    r[i] = s3(NULL, kv, t_end, 10.0);
    assert_int_equal(r[i].rc, HF_OK);
    assert_int_equal(r[i].stop, long_run ? HF_STOP_EVENT : HF_STOP_TEND);
    if (!(r[i].gmin > 1e-4)) fail_msg("case 12b: gap %.3g d with the repulsion", r[i].gmin);
  }
  if (!long_run) {
    const double e1 = max_diff(r[0].x, r[2].x, 3 * MAXB), e2 = max_diff(r[1].x, r[2].x, 3 * MAXB);
    print_message("case 12b: position errors at t = %g against rtol 1e-9: %.3g (rtol 1e-6), %.3g (rtol 1e-7)\n",
                  t_end, e1, e2);
    check_falls("case 12b", e1, e2);
  }
}

/* Arguments: [--long] [PATTERN] (a cmocka test filter such as "*case12*", so
 * that ctest runs each case as its own test). */
int main(int argc, char **argv) {
  for (int i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--long") == 0)
      long_run = 1;
    else
      cmocka_set_test_filter(argv[i]);
  }
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_case6_touching_ends),
      cmocka_unit_test(test_case8_s1_symmetry),
      cmocka_unit_test(test_case9_far_apart),
      cmocka_unit_test(test_case12_gap_floor),
      cmocka_unit_test(test_case12_repulsion),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
