/* Steppers: observed orders on an ODE with a known solution, adaptive error
 * against tolerance, rejected steps, output times, the stopping event. */
#include <stdlib.h>
#include <math.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

/* With free draining, a = 1 and eta = 1/(6 pi) the mobility is the identity, so
 * dx/dt = F(t, x). The force rotates about z with rate w and decays z with rate lam. */
#define W 1.3
#define LAM 0.7

static t_spin spin = {W, LAM};

static const double x0[6] = {1.0, 0.2, 0.5, -0.4, 0.8, -1.0};

static void exact(double t, double *x) {
  for (int i = 0; i < 2; i++) {
    const double *p = x0 + 3 * i;
    x[3 * i] = cos(W * t) * p[0] - sin(W * t) * p[1];
    x[3 * i + 1] = sin(W * t) * p[0] + cos(W * t) * p[1];
    x[3 * i + 2] = exp(-LAM * t) * p[2];
  }
}

typedef struct rig {
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
} rig;

static void rig_make(rig *r, const char *stepper) {
  assert_int_equal(hf_system_create(&r->sys), HF_OK);
  hf_system_set_radius(r->sys, 1.0);
  hf_system_set_viscosity(r->sys, 1.0 / (6 * T_PI));
  assert_int_equal(hf_system_add_fiber(r->sys, 2, x0), HF_OK);
  hf_system_set_force_fn(r->sys, t_spin_field, &spin);
  assert_int_equal(hf_mobility_create(&r->mob, "free", 1.0, 1.0 / (6 * T_PI)), HF_OK);
  assert_int_equal(hf_stepper_create(&r->st, stepper, r->sys, r->mob), HF_OK);
}

static void rig_free(rig *r) {
  hf_stepper_destroy(&r->st);
  hf_mobility_destroy(&r->mob);
  hf_system_destroy(&r->sys);
}

/* Error at T = 2 with steps of exactly h. */
static double error_with_step(const char *name, double h) {
  rig r;
  rig_make(&r, name);
  if (hf_stepper_is_adaptive(r.st)) {
    hf_stepper_set_tolerances(r.st, 1e6, 1e6); /* accept everything: measure the propagator */
  }
  hf_stepper_set_dt(r.st, h);
  double t = 0.0;
  const int nsteps = (int)lround(2.0 / h);
  for (int k = 1; k <= nsteps; k++) assert_int_equal(hf_stepper_step(r.st, &t, k * h), HF_OK);
  assert_true(t == nsteps * h);
  double xe[6];
  exact(t, xe);
  const double *x = hf_system_positions(r.sys);
  double err = 0;
  for (int i = 0; i < 6; i++) err = fmax(err, fabs(x[i] - xe[i]));
  rig_free(&r);
  return err;
}

static void check_order(const char *name, double h, int order) {
  const double e1 = error_with_step(name, h), e2 = error_with_step(name, h / 2);
  const double p = log2(e1 / e2);
  if (fabs(p - order) > 0.25) fail_msg("%s: observed order %.3f, expected %d (errors %.3g, %.3g)", name, p, order, e1, e2);
}

static void test_orders(void **state) {
  (void)state;
  check_order("euler", 0.01, 1);
  check_order("rk4", 0.05, 4);
  check_order("dopri5", 0.1, 5);
}

static void test_adaptive_error_scales_with_tolerance(void **state) {
  (void)state;
  double prev = INFINITY;
  for (double tol = 1e-4; tol >= 1e-10; tol *= 1e-2) {
    rig r;
    rig_make(&r, "dopri5");
    hf_stepper_set_tolerances(r.st, tol, tol);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(r.st, &t, 5.0, 0.0, NULL, NULL), HF_OK);
    assert_true(t == 5.0);
    assert_int_equal(hf_stepper_stop_reason(r.st), HF_STOP_TEND);
    double xe[6];
    exact(5.0, xe);
    double err = 0;
    for (int i = 0; i < 6; i++) err = fmax(err, fabs(hf_system_positions(r.sys)[i] - xe[i]));
    if (!(err < 50 * tol)) fail_msg("tol %g: error %g", tol, err);
    if (!(err < prev / 20)) fail_msg("tol %g: error %g did not fall with the tolerance (prev %g)", tol, err, prev);
    prev = err;
    assert_true(hf_stepper_num_steps(r.st) > 0);
    assert_int_equal(hf_stepper_num_force_evals(r.st), hf_stepper_num_mobility_evals(r.st));
    rig_free(&r);
  }
}

/* A fiber pulled hard: large trial steps leave the FENE window. */
static void stiff_rig(rig *r, const char *stepper) {
  const double pi = T_PI;
  const double c[3] = {0, 0, 0};
  assert_int_equal(hf_system_create(&r->sys), HF_OK);
  hf_system_add_straight_fiber(r->sys, c, 110 * pi / 180, 0, 4, 1.01);
  t_paper_material(r->sys);
  hf_mobility_create(&r->mob, "rp", 0.5, 1 / pi);
  assert_int_equal(hf_stepper_create(&r->st, stepper, r->sys, r->mob), HF_OK);
}

static void test_rejected_steps_are_retried(void **state) {
  (void)state;
  rig r;
  stiff_rig(&r, "dopri5");
  hf_stepper_set_dt(r.st, 50.0); /* far too large a first step */
  hf_stepper_set_tolerances(r.st, 1e-3, 1e-3);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(r.st, &t, 100.0, 10.0, NULL, NULL), HF_OK);
  assert_true(hf_stepper_num_rejected(r.st) > 0);
  double f[12];
  assert_int_equal(hf_system_forces(r.sys, t, NULL, f), HF_OK); /* bonds inside the window */
  rig_free(&r);
}

/* max_steps bounds the trials of one accepted step: a far too large first
 * step needs several rejections, so a budget of 2 gives up, unchanged. */
static void test_max_steps_per_step(void **state) {
  (void)state;
  rig r;
  stiff_rig(&r, "dopri5");
  hf_stepper_set_dt(r.st, 50.0);
  hf_stepper_set_tolerances(r.st, 1e-3, 1e-3);
  assert_int_equal(hf_stepper_set_max_steps(r.st, 2), HF_OK);
  double before[12], t = 0.0;
  memcpy(before, hf_system_positions(r.sys), sizeof before);
  assert_int_equal(hf_stepper_step(r.st, &t, 100.0), HF_ESTEP);
  assert_true(t == 0.0);
  assert_int_equal(hf_stepper_num_rejected(r.st), 2);
  assert_memory_equal(before, hf_system_positions(r.sys), sizeof before);
  /* unlimited again: the same step succeeds, and a whole run is not bounded
   * by the per-step budget */
  assert_int_equal(hf_stepper_set_max_steps(r.st, 0), HF_OK);
  assert_int_equal(hf_stepper_step(r.st, &t, 100.0), HF_OK);
  assert_int_equal(hf_stepper_set_max_steps(r.st, 20), HF_OK);
  assert_int_equal(hf_stepper_integrate(r.st, &t, 100.0, 0.0, NULL, NULL), HF_OK);
  assert_true(hf_stepper_num_steps(r.st) > 20);
  rig_free(&r);
}

static void test_fixed_step_refused(void **state) {
  (void)state;
  rig r;
  stiff_rig(&r, "rk4");
  hf_stepper_set_dt(r.st, 50.0);
  double before[12], t = 0.0;
  memcpy(before, hf_system_positions(r.sys), sizeof before);
  assert_int_equal(hf_stepper_step(r.st, &t, 100.0), HF_ESTEP);
  const char *msg;
  assert_int_equal(hf_stepper_last_error(r.st, &msg), HF_ESTEP);
  assert_non_null(strstr(msg, "refused"));
  assert_true(t == 0.0);
  assert_memory_equal(before, hf_system_positions(r.sys), sizeof before);
  rig_free(&r);
}

typedef struct outs {
  size_t n;
  double t[64];
  size_t k[64];
} outs;

static int record(const hf_system *sys, double t, size_t k, void *ud) {
  (void)sys;
  outs *o = ud;
  if (o->n < 64) {
    o->t[o->n] = t;
    o->k[o->n] = k;
  }
  o->n++;
  return 0;
}

/* Positions of the observer calls (4 beads: 12 numbers each). */
typedef struct traj {
  size_t n;
  double t[128], x[128][12];
} traj;

static int record_x(const hf_system *sys, double t, size_t k, void *ud) {
  (void)k;
  traj *o = ud;
  if (o->n < 128) {
    o->t[o->n] = t;
    memcpy(o->x[o->n], hf_system_positions(sys), sizeof o->x[0]);
  }
  o->n++;
  return 0;
}

/* Dense output: the output interval does not shorten the steps (the same steps
 * and the same final state, bit for bit, as without outputs), and the
 * interpolated positions agree with those of a run that lands on every output
 * time to the tolerance's level. */
static void test_dense_output(void **state) {
  (void)state;
  const char *names[2] = {"dopri5", "ros34pw2"};
  for (int s = 0; s < 2; s++) {
    traj dense = {0}, landed = {0};
    size_t steps[3];
    double xend[3][12];
    for (int v = 0; v < 3; v++) {
      rig r;
      stiff_rig(&r, names[s]);
      hf_stepper_set_tolerances(r.st, 1e-8, 1e-10);
      assert_int_equal(hf_stepper_dense_output(r.st), 1); /* the default */
      if (v == 1) assert_int_equal(hf_stepper_set_dense_output(r.st, 0), HF_OK);
      double t = 0.0;
      traj *o = v == 0 ? &dense : &landed;
      assert_int_equal(hf_stepper_integrate(r.st, &t, 60.0, v == 2 ? 0.0 : 0.5, v == 2 ? NULL : record_x, o),
                       HF_OK);
      assert_true(t == 60.0);
      steps[v] = hf_stepper_num_steps(r.st);
      memcpy(xend[v], hf_system_positions(r.sys), sizeof xend[v]);
      rig_free(&r);
    }
    assert_int_equal(dense.n, 121);
    assert_int_equal(landed.n, 121);
    double worst = 0.0;
    for (size_t i = 0; i < dense.n; i++) {
      assert_true(dense.t[i] == landed.t[i]);
      assert_true(dense.t[i] == 0.5 * (double)i);
      for (int c = 0; c < 12; c++) worst = fmax(worst, fabs(dense.x[i][c] - landed.x[i][c]));
    }
    print_message("%s: %zu steps with dense output, %zu landing on every 0.5, %zu without outputs; "
                  "interpolated vs landed positions %.3g\n", names[s], steps[0], steps[1], steps[2], worst);
    assert_int_equal(steps[0], steps[2]); /* the outputs do not touch the steps */
    assert_memory_equal(xend[0], xend[2], sizeof xend[0]); /* nor the result, to the bit */
    assert_true(steps[1] > steps[0]);
    assert_true(worst < 5e-8); /* measured 4.6e-9 (dopri5), 2.8e-9 (ros34pw2) */
  }
  /* fixed-step steppers land on their outputs */
  rig r;
  stiff_rig(&r, "rk4");
  assert_int_equal(hf_stepper_dense_output(r.st), 0);
  assert_int_equal(hf_stepper_set_dense_output(r.st, 1), HF_ENOTSUP);
  rig_free(&r);
}


/* The exact flow of the spin field over a time tau from state y. */
static void spin_flow(const double *y, double tau, double *out) {
  for (int i = 0; i < 2; i++) {
    const double *p = y + 3 * i;
    out[3 * i] = cos(W * tau) * p[0] - sin(W * tau) * p[1];
    out[3 * i + 1] = sin(W * tau) * p[0] + cos(W * tau) * p[1];
    out[3 * i + 2] = exp(-LAM * tau) * p[2];
  }
}

#define DENSE_MAX_STEPS 4096
/* The accepted steps of a run and the interpolation error of its dense output
 * at the rows nearest their midpoints, against the exact flow from each step's
 * start (so the error is the step's own, not the accumulated one). */
typedef struct mids {
  size_t n;
  double t[DENSE_MAX_STEPS + 1], y[DENSE_MAX_STEPS + 1][6];
  double rtol, atol, dt_out, worst;
  size_t seen, step;
} mids;

static int midpoint_error(const hf_system *sys, double t, size_t k, void *ud) {
  (void)k;
  mids *m = ud;
  while (m->step + 1 < m->n && m->t[m->step + 1] <= t) m->step++;
  const size_t s = m->step;
  if (s + 1 >= m->n || fabs(t - 0.5 * (m->t[s] + m->t[s + 1])) > 0.5 * m->dt_out) return 0;
  double ref[6];
  spin_flow(m->y[s], t - m->t[s], ref);
  const double *x = hf_system_positions(sys);
  double e = 0.0, size = 0.0;
  for (int c = 0; c < 6; c++) {
    e = fmax(e, fabs(x[c] - ref[c]));
    size = fmax(size, fabs(ref[c]));
  }
  m->worst = fmax(m->worst, e / (m->atol + m->rtol * size));
  m->seen++;
  return 0;
}

/* Dense output of the method's own order (issue 10 section 5): at the step
 * midpoints the interpolant's error stays below the tolerance (atol + rtol
 * |y|_max) as rtol falls. Measured: dopri5's 4th-order continuous extension
 * 0.18, 0.16, 0.16 at rtol 1e-5, 1e-7, 1e-9 (0.16 at 1e-11); ROS34PW2's
 * cubic Hermite, of its own order, 0.027, 0.0056, 0.0013. The cubic Hermite
 * on dopri5's steps grew like rtol^(-1/5): 4.1, 10.2, 25.7 (64 at 1e-11). */
static void test_dense_order(void **state) {
  (void)state;
  const char *names[2] = {"dopri5", "ros34pw2"};
  const double rtols[3] = {1e-5, 1e-7, 1e-9};
  static mids m;
  for (int s = 0; s < 2; s++)
    for (int q = 0; q < 3; q++) {
      memset(&m, 0, sizeof m);
      m.rtol = rtols[q];
      m.atol = 1e-2 * rtols[q];
      m.dt_out = 1e-4;
      rig r;
      rig_make(&r, names[s]);
      hf_stepper_set_tolerances(r.st, m.rtol, m.atol);
      double t = 0.0;
      memcpy(m.y[0], x0, sizeof m.y[0]);
      for (m.n = 1; t < 3.0; m.n++) {
        assert_true(m.n <= DENSE_MAX_STEPS);
        assert_int_equal(hf_stepper_step(r.st, &t, 3.0), HF_OK);
        m.t[m.n] = t;
        memcpy(m.y[m.n], hf_system_positions(r.sys), sizeof m.y[0]);
      }
      rig_free(&r);
      /* the same steps again, with dense output rows every 1e-4 */
      rig_make(&r, names[s]);
      hf_stepper_set_tolerances(r.st, m.rtol, m.atol);
      t = 0.0;
      assert_int_equal(hf_stepper_integrate(r.st, &t, 3.0, m.dt_out, midpoint_error, &m), HF_OK);
      assert_int_equal(hf_stepper_num_steps(r.st), m.n - 1);
      rig_free(&r);
      print_message("%s rtol %g: %zu steps, interpolation error at %zu midpoints <= %.3g rtol-units\n", names[s],
                    m.rtol, m.n - 1, m.seen, m.worst);
      assert_true(m.seen + 2 >= m.n - 1); /* nearly every step has a row near its midpoint */
      assert_true(m.worst <= 1.0);
    }
}

static void test_output_times(void **state) {
  (void)state;
  const char *names[3] = {"euler", "rk4", "dopri5"};
  for (int s = 0; s < 3; s++) {
    rig r;
    rig_make(&r, names[s]);
    hf_stepper_set_dt(r.st, 0.03);
    outs o = {0};
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(r.st, &t, 1.05, 0.1, record, &o), HF_OK);
    assert_int_equal(o.n, 12); /* 0, 0.1, ..., 1.0, and the end 1.05 */
    for (size_t i = 0; i < 11; i++) {
      assert_true(o.t[i] == (double)i * 0.1);
      assert_int_equal(o.k[i], i);
    }
    assert_true(o.t[11] == 1.05);
    assert_int_equal(o.k[11], 11);
    rig_free(&r);
  }
}

/* Two one-bead fibers approaching at unit speed along x. */
static int approach(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t; (void)x; (void)ud; (void)n;
  f[3] += -1.0;
  return 0;
}

static void test_stop_event(void **state) {
  (void)state;
  const char *names[2] = {"rk4", "dopri5"};
  for (int s = 0; s < 2; s++) {
    hf_system *sys;
    hf_mobility *mob;
    hf_stepper *st;
    const double a[3] = {0, 0, 0}, b[3] = {5, 0, 0};
    hf_system_create(&sys);
    hf_system_set_radius(sys, 1.0);
    hf_system_set_viscosity(sys, 1.0 / (6 * T_PI));
    hf_system_add_fiber(sys, 1, a);
    hf_system_add_fiber(sys, 1, b);
    hf_system_set_force_fn(sys, approach, NULL);
    hf_mobility_create(&mob, "free", 1.0, 1.0 / (6 * T_PI));
    hf_stepper_create(&st, names[s], sys, mob);
    hf_stepper_set_dt(st, 0.3);
    assert_int_equal(hf_stepper_set_stop_end_distance(st, 2.005), HF_OK);
    outs o = {0};
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 100.0, 1.0, record, &o), HF_OK);
    assert_int_equal(hf_stepper_stop_reason(st), HF_STOP_EVENT);
    double d;
    hf_pair_end_distance(sys, 0, 1, &d);
    assert_close(d, 2.005, 1e-9);
    assert_close(t, 5.0 - 2.005, 1e-9);
    /* absolute positions at the stop: bead 0 never moved, bead 1 at x = 2.005
     * (the centroid moves, so a stop state published in the frame of the
     * overshooting step's end would be shifted) */
    assert_close(hf_system_positions(sys)[0], 0.0, 1e-9);
    assert_close(hf_system_positions(sys)[3], 2.005, 1e-9);
    assert_true(o.t[o.n - 1] == t); /* the last row is the stop time */
    assert_int_equal(o.k[o.n - 1], 3);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
}

static void test_stepper_errors(void **state) {
  (void)state;
  rig r;
  rig_make(&r, "dopri5");
  hf_stepper *bad = (hf_stepper *)&bad;
  assert_int_equal(hf_stepper_create(&bad, "leapfrog", r.sys, r.mob), HF_EINVAL);
  assert_null(bad);
  assert_int_equal(hf_stepper_create(&bad, "rk4", NULL, r.mob), HF_EINVAL);
  assert_int_equal(hf_stepper_set_dt(r.st, -1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_tolerances(r.st, 0, 0), HF_EINVAL);
  assert_int_equal(hf_stepper_set_tolerances(r.st, NAN, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_dt_limits(r.st, 0, 1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_stop_end_distance(r.st, -1), HF_EINVAL);
  assert_int_equal(hf_stepper_set_stop_end_distance(r.st, 1), HF_OK);
  double t = 0.0;
  /* a stop distance with one fiber is an error */
  assert_int_equal(hf_stepper_integrate(r.st, &t, 1.0, 0.1, NULL, NULL), HF_EINVAL);
  hf_stepper_set_stop_end_distance(r.st, 0);
  assert_int_equal(hf_stepper_integrate(r.st, &t, -1.0, 0.1, NULL, NULL), HF_EINVAL);
  assert_int_equal(hf_stepper_step(r.st, &t, 0.0), HF_EINVAL);
  assert_int_equal(hf_stepper_step(r.st, NULL, 1.0), HF_EINVAL);
  /* a tiny step limit: step-size underflow is reported */
  assert_int_equal(hf_stepper_set_dt_limits(r.st, 0.5, 1.0), HF_OK);
  hf_stepper_set_tolerances(r.st, 1e-12, 1e-12);
  assert_int_equal(hf_stepper_integrate(r.st, &t, 1.0, 0.1, NULL, NULL), HF_ESTEP);
  const char *msg;
  hf_stepper_last_error(r.st, &msg);
  assert_non_null(strstr(msg, "dt_min"));
  assert_string_equal(hf_stepper_name(r.st), "dopri5");
  assert_int_equal(hf_stepper_order(r.st), 5);
  assert_int_equal(hf_stepper_stop_reason(NULL), HF_STOP_NONE);
  rig_free(&r);
  hf_stepper_destroy(NULL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_orders),          cmocka_unit_test(test_adaptive_error_scales_with_tolerance),
      cmocka_unit_test(test_rejected_steps_are_retried), cmocka_unit_test(test_fixed_step_refused),
      cmocka_unit_test(test_max_steps_per_step),
      cmocka_unit_test(test_dense_output),
      cmocka_unit_test(test_dense_order),
      cmocka_unit_test(test_output_times),    cmocka_unit_test(test_stop_event),
      cmocka_unit_test(test_stepper_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
