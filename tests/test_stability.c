/* Stability suite (ctest label `stability`), shortened to fit CI: the stiff and
 * extreme cases that need no multipole mobility. Every case checks that the run
 * ends without error, that positions are finite and every bond stays inside its
 * finite-extension window, and where it says so that results converge as the
 * tolerance is tightened. */
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

#define L0 1.01
#define DELTA 0.01
#define K_PAPER 14.544
#define A_PAPER 0.91809

typedef struct setup {
  size_t nfib, nbeads; /* fibers of nbeads beads */
  double k, A, weight; /* weight of one fiber (N m g), spread over its beads */
  double spacing;      /* fibers on a square grid in the xy plane, this far apart */
  double theta, phi;   /* orientation of every fiber */
  double stretch;      /* initial bond length l0 + stretch * delta */
  const char *stepper;
  double rtol, T;
} setup;

typedef struct result {
  int rc;
  size_t steps, rejected, n3;
  double max_bond;  /* max |l - l0| / delta at the end */
  double max_bend;  /* max bending angle at the end */
  double x[3 * 200];
} result;

static void geometry(const hf_system *sys, double *max_bond, double *max_bend) {
  const double *x = hf_system_positions(sys);
  double mb = 0.0, mbe = 0.0;
  for (size_t f = 0; f < hf_system_num_fibers(sys); f++) {
    size_t first, count;
    hf_system_fiber_range(sys, f, &first, &count);
    for (size_t n = first; n + 1 < first + count; n++) {
      double b[3], l = 0.0;
      for (int a = 0; a < 3; a++) {
        b[a] = x[3 * (n + 1) + a] - x[3 * n + a];
        l += b[a] * b[a];
      }
      mb = fmax(mb, fabs(sqrt(l) - L0) / DELTA);
      if (n > first) {
        double p[3], c = 0.0, lp = 0.0;
        for (int a = 0; a < 3; a++) {
          p[a] = x[3 * n + a] - x[3 * (n - 1) + a];
          c += p[a] * b[a];
          lp += p[a] * p[a];
        }
        mbe = fmax(mbe, acos(fmin(1.0, c / sqrt(lp * l))));
      }
    }
  }
  *max_bond = mb;
  *max_bend = mbe;
}

static hf_system *build(const setup *s) {
  hf_system *sys;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  const size_t side = (size_t)ceil(sqrt((double)s->nfib));
  const double l = L0 + s->stretch * DELTA;
  for (size_t f = 0; f < s->nfib; f++) {
    const double c[3] = {s->spacing * (double)(f % side), s->spacing * (double)(f / side), 0.0};
    assert_int_equal(hf_system_add_straight_fiber(sys, c, s->theta, s->phi, s->nbeads, l), HF_OK);
  }
  assert_int_equal(hf_system_add_fene(sys, s->k, L0, DELTA), HF_OK);
  assert_int_equal(hf_system_add_bending(sys, s->A, L0), HF_OK);
  const double g[3] = {0, 0, -s->weight / (double)s->nbeads};
  assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
  return sys;
}

static result run(const setup *s) {
  hf_system *sys = build(s);
  hf_mobility *mob;
  hf_stepper *st;
  assert_int_equal(hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI), HF_OK);
  assert_int_equal(hf_stepper_create(&st, s->stepper, sys, mob), HF_OK);
  hf_stepper_set_tolerances(st, s->rtol, 1e-2 * s->rtol);
  result r;
  memset(&r, 0, sizeof r);
  double t = 0.0;
  r.rc = hf_stepper_integrate(st, &t, s->T, 0.0, NULL, NULL);
  if (r.rc != HF_OK) {
    const char *msg;
    hf_stepper_last_error(st, &msg);
    fail_msg("%s: run failed at t = %g: %s", s->stepper, t, msg);
  }
  r.steps = hf_stepper_num_steps(st);
  r.rejected = hf_stepper_num_rejected(st);
  r.n3 = 3 * hf_system_num_beads(sys);
  assert_true(r.n3 <= 600);
  memcpy(r.x, hf_system_positions(sys), r.n3 * sizeof(double));
  for (size_t i = 0; i < r.n3; i++) assert_true(isfinite(r.x[i]));
  geometry(sys, &r.max_bond, &r.max_bend);
  assert_true(r.max_bond < 1.0);
  double *f = malloc(r.n3 * sizeof *f);
  assert_int_equal(hf_system_forces(sys, t, NULL, f), HF_OK);
  free(f);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return r;
}

static double diff(const result *a, const result *b) {
  double e = 0.0;
  for (size_t i = 0; i < a->n3; i++) e = fmax(e, fabs(a->x[i] - b->x[i]));
  return e;
}

/* Errors at two tolerances against a tighter run: they must fall. */
static void check_convergence(setup s, double tol1, double tol2, double tolref, const char *what) {
  s.rtol = tolref;
  result *ref = malloc(sizeof *ref), *r1 = malloc(sizeof *r1), *r2 = malloc(sizeof *r2);
  *ref = run(&s);
  s.rtol = tol1;
  *r1 = run(&s);
  s.rtol = tol2;
  *r2 = run(&s);
  const double e1 = diff(r1, ref), e2 = diff(r2, ref);
  print_message("%s: errors %.3g (rtol %.0e, %zu steps), %.3g (rtol %.0e, %zu steps); reference %zu steps\n",
                what, e1, tol1, r1->steps, e2, tol2, r2->steps, ref->steps);
  if (!(e2 < 0.2 * e1)) fail_msg("%s: no convergence with the tolerance (%g then %g)", what, e1, e2);
  free(ref);
  free(r1);
  free(r2);
}

static const setup paper = {1, 4, K_PAPER, A_PAPER, 1.0, 0.0, 110 * T_PI / 180, 0.3, 0.0, "ros34pw2", 1e-6, 20.0};

static void test_stiff_springs(void **state) {
  (void)state;
  setup s = paper;
  s.k = 1000 * K_PAPER;
  check_convergence(s, 1e-5, 1e-7, 1e-9, "k = 14544");
}

/* B = L0^2 N m g / A = 0.1 with stiff springs (k = 14544): the fiber stays
 * straight and, like a rigid centrosymmetric rod, settles without turning
 * (the paper's k = 14.544 lets the end bonds stretch unequally, which turns
 * the fiber by ~4e-3 rad in 50 tau whatever A). */
static void test_stiff_bending(void **state) {
  (void)state;
  setup s = paper;
  const double Lc = 3 * L0 + 1.0;
  s.A = Lc * Lc / 0.1;
  s.k = 1000 * K_PAPER;
  s.T = 50.0;
  const result r = run(&s);
  double v[3];
  for (int a = 0; a < 3; a++) v[a] = r.x[9 + a] - r.x[a];
  const double nv = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  const double th = acos(v[2] / nv);
  print_message("B = 0.1: %zu steps, max bend %.3g rad, theta %.9f (start %.9f) rad, fell %.3f\n", r.steps,
                r.max_bend, th, s.theta, -0.25 * (r.x[2] + r.x[5] + r.x[8] + r.x[11]));
  assert_true(r.max_bend < 1e-3);
  assert_close(th, s.theta, 1e-3);
  /* the flexible fiber of the paper (B = 17.69) does bend and turn */
  setup p = paper;
  p.T = 50.0;
  const result q = run(&p);
  for (int a = 0; a < 3; a++) v[a] = q.x[9 + a] - q.x[a];
  const double thq = acos(v[2] / sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
  print_message("B = 17.69: max bend %.3g rad, theta %.6f rad\n", q.max_bend, thq);
  assert_true(q.max_bend > 50 * r.max_bend);
  assert_true(fabs(thq - s.theta) > 10 * fabs(th - s.theta));
}

static void test_flexible(void **state) {
  (void)state;
  setup s = paper;
  s.nbeads = 20;
  s.A = 0.01 * A_PAPER;
  s.T = 10.0;
  check_convergence(s, 1e-5, 1e-7, 1e-9, "N = 20, A = 0.0092");
}

static void test_long_fibers(void **state) {
  (void)state;
  const size_t ns[2] = {50, 100};
  for (int i = 0; i < 2; i++) {
    setup s = paper;
    s.nbeads = ns[i];
    s.T = 5.0;
    s.rtol = 1e-5;
    const result r = run(&s);
    print_message("N = %zu: %zu steps, %zu rejected, max bond %.3g of the window, max bend %.3g\n", ns[i],
                  r.steps, r.rejected, r.max_bond, r.max_bend);
    if (i == 0) check_convergence(s, 1e-5, 1e-7, 1e-9, "N = 50");
  }
}

static void test_many_fibers(void **state) {
  (void)state;
  setup s = paper;
  s.nfib = 20;
  s.nbeads = 10;
  s.theta = 0.5 * T_PI; /* horizontal, side by side */
  s.phi = 0.0;
  s.spacing = 12.0;
  s.T = 1.0;
  s.rtol = 1e-5;
  const result r = run(&s);
  print_message("20 x 10 beads: %zu steps, %zu rejected, max bond %.3g, max bend %.3g\n", r.steps, r.rejected,
                r.max_bond, r.max_bend);
  check_convergence(s, 1e-3, 1e-5, 1e-7, "20 x 10 beads");
}

/* Bonds at 0.99 of the window relax back without leaving it. */
static void test_near_limit_start(void **state) {
  (void)state;
  const char *names[2] = {"ros34pw2", "dopri5"};
  for (int i = 0; i < 2; i++) {
    setup s = paper;
    s.stretch = 0.99;
    s.stepper = names[i];
    s.T = 5.0;
    const result r = run(&s);
    s.stretch = 0.0;
    const result q = run(&s); /* from rest length: the same quasi-static stretch */
    print_message("%s from 0.99 of the window: %zu steps, %zu rejected, max bond at the end %.4g (from l0: %.4g)\n",
                  names[i], r.steps, r.rejected, r.max_bond, q.max_bond);
    assert_close(r.max_bond, q.max_bond, 0.02);
  }
}

/* No gravity: the fiber in elastic equilibrium does not move. */
static void test_zero_gravity(void **state) {
  (void)state;
  const char *names[2] = {"ros34pw2", "dopri5"};
  for (int i = 0; i < 2; i++) {
    setup s = paper;
    s.weight = 0.0;
    s.stepper = names[i];
    s.nbeads = 6;
    s.T = 100.0;
    hf_system *sys = build(&s);
    double x0[18];
    memcpy(x0, hf_system_positions(sys), sizeof x0);
    hf_system_destroy(&sys);
    const result r = run(&s);
    /* ros34pw2 damps the bond modes; dopri5 steps beyond their stability
     * limit, so round-off grows in them until the error control sees it */
    double dx = 0.0;
    for (int j = 0; j < 18; j++) dx = fmax(dx, fabs(r.x[j] - x0[j]));
    print_message("%s, no gravity: moved by %.3g in %zu steps\n", names[i], dx, r.steps);
    assert_true(dx <= (i == 0 ? 1e-12 : 100 * s.rtol));
  }
}

/* A callback that returns NaN forces: a clean error, the state unchanged. */
static int nan_after(double t, size_t n, const double *x, double *f, void *ud) {
  (void)x;
  const double t_bad = *(const double *)ud;
  if (t >= t_bad)
    for (size_t i = 0; i < 3 * n; i++) f[i] = NAN;
  return 0;
}

static void test_nan_callback(void **state) {
  (void)state;
  const char *names[3] = {"ros34pw2", "dopri5", "rk4"};
  for (int i = 0; i < 3; i++) {
    for (int when = 0; when < 2; when++) {
      setup s = paper;
      hf_system *sys = build(&s);
      hf_mobility *mob;
      hf_stepper *st;
      double t_bad = when ? 1.0 : 0.0;
      hf_system_set_force_fn(sys, nan_after, &t_bad);
      hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
      hf_stepper_create(&st, names[i], sys, mob);
      hf_stepper_set_dt(st, 0.05);
      double t = 0.0;
      int rc;
      if (when) assert_int_equal(hf_stepper_integrate(st, &t, 0.75, 0.25, NULL, NULL), HF_OK);
      double x0[12];
      memcpy(x0, hf_system_positions(sys), sizeof x0);
      const double t0 = t;
      rc = hf_stepper_integrate(st, &t, 5.0, 0.25, NULL, NULL);
      const char *msg;
      assert_int_equal(hf_stepper_last_error(st, &msg), rc);
      print_message("%s, NaN from t = %g: status %d (%s), t = %g\n", names[i], t_bad, rc, msg, t);
      assert_true(rc == HF_EDOMAIN || rc == HF_ESTEP);
      assert_non_null(strstr(msg, "not finite"));
      assert_true(t >= t0 && t < fmax(t_bad, t0) + 1e-9);
      const double *x = hf_system_positions(sys);
      for (int j = 0; j < 12; j++) assert_true(isfinite(x[j]));
      if (t == t0) assert_memory_equal(x, x0, sizeof x0);
      hf_stepper_destroy(&st);
      hf_mobility_destroy(&mob);
      hf_system_destroy(&sys);
    }
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_stiff_springs), cmocka_unit_test(test_stiff_bending),
      cmocka_unit_test(test_flexible),      cmocka_unit_test(test_long_fibers),
      cmocka_unit_test(test_many_fibers),   cmocka_unit_test(test_near_limit_start),
      cmocka_unit_test(test_zero_gravity),  cmocka_unit_test(test_nan_callback),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
