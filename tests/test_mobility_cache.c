/* The stepper's mobility cache (lib/stepper/mobility_cache.c) through the
 * public API: it knows the evaluator's settings (generation), it honours the
 * constant flag of plug-in evaluators, and its reuse of the matrix for the
 * velocities keeps the error proportional to rtol near contact. */
#include <stdlib.h>
#include <string.h>

#include "test_util.h"

#define NB 3 /* beads per fiber */

/* Two fibers of NB beads; with cross = 1 the second lies across the first,
 * its middle bead a gap g below the first's. */
static hf_system *two_fibers(int cross, double gap) {
  hf_system *sys = NULL;
  const double ca[3] = {0, 0, 1.0 + gap}, cb[3] = {0, cross ? 0.0 : -1.5, 0};
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_straight_fiber(sys, ca, T_PI / 2, 0.0, NB, 1.01), HF_OK);
  assert_int_equal(hf_system_add_straight_fiber(sys, cb, T_PI / 2, cross ? T_PI / 2 : 0.0, NB, 1.01), HF_OK);
  assert_int_equal(hf_system_add_fene(sys, 14.544, 1.01, 0.01), HF_OK);
  assert_int_equal(hf_system_add_bending(sys, 0.91809, 1.01), HF_OK);
  return sys;
}

/* Both fibers fall; the upper one is 4 % heavier and presses on the lower. */
static int press(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t, (void)x, (void)ud;
  for (size_t i = 0; i < n; i++) f[3 * i + 2] -= i < n / 2 ? 0.26 : 0.25;
  return 0;
}

static void max_diff(const double *a, const double *b, size_t n, double *d) {
  *d = 0.0;
  for (size_t i = 0; i < n; i++) *d = fmax(*d, fabs(a[i] - b[i]));
}

/* Changing the order without hf_stepper_reset: the next step computes a new
 * matrix (before: L = 3 -> 1 kept the L = 3 matrix), and the run continues as
 * one restarted with the new order. */
static void test_settings_change_drops_matrix(void **state) {
  (void)state;
  double x_changed[6 * NB], x_fresh[6 * NB];
  for (int variant = 0; variant < 2; variant++) {
    hf_system *sys = two_fibers(0, 0.0);
    const double g[3] = {0, 0, -0.25};
    assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
    hf_mobility *mob = NULL;
    hf_stepper *st = NULL;
    assert_int_equal(hf_mobility_create(&mob, "multipole", 0.5, hf_system_viscosity(sys)), HF_OK);
    assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 5.0, 0.0, NULL, NULL), HF_OK);
    const size_t m0 = hf_stepper_num_mobility_matrices(st);
    const uint64_t gen = hf_mobility_settings_generation(mob);
    assert_int_equal(hf_mobility_set_order(mob, 1), HF_OK);
    assert_true(hf_mobility_settings_generation(mob) > gen);
    if (variant == 1) assert_int_equal(hf_stepper_reset(st), HF_OK); /* the reference: a restart */
    assert_int_equal(hf_stepper_step(st, &t, 100.0), HF_OK);
    const size_t m1 = hf_stepper_num_mobility_matrices(st);
    if (variant == 0) {
      print_message("L = 3 -> 1 without reset: matrices %zu before, %zu after one step\n", m0, m1);
      assert_true(m1 > m0);
    }
    assert_int_equal(hf_stepper_integrate(st, &t, 10.0, 0.0, NULL, NULL), HF_OK);
    memcpy(variant ? x_fresh : x_changed, hf_system_positions(sys), sizeof x_fresh);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  double d;
  max_diff(x_changed, x_fresh, 6 * NB, &d);
  print_message("continued after L = 3 -> 1 vs restarted: positions differ by %.3g\n", d);
  /* the step sizes differ (a restart forgets them): agreement at the tolerance's level */
  assert_true(d < 1e-5);
}

/* A plug-in evaluator with a parameter: mu0 s I (constant) or with a
 * configuration-dependent factor. Its setter bumps the generation. */
typedef struct scaled {
  double s;
  int constant;
} scaled;

static int scaled_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  const scaled *p = impl;
  const double mu0 = 1.0 / (6.0 * T_PI * hf_mobility_viscosity(m) * hf_mobility_radius(m));
  for (size_t i = 0; i < 3 * n; i++) u[i] = mu0 * p->s * (p->constant ? 1.0 : 1.0 / (1.0 + 0.01 * x[i] * x[i])) * f[i];
  return HF_OK;
}

static int scaled_set(hf_mobility *m, double s) {
  ((scaled *)hf_mobility_impl(m))->s = s;
  return hf_mobility_settings_changed(m);
}

static void test_plugin_generation_and_constant(void **state) {
  (void)state;
  for (int constant = 0; constant < 2; constant++) {
    hf_system *sys = two_fibers(0, 0.0);
    const double g[3] = {0, 0, -0.25};
    assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
    scaled p = {1.0, constant};
    const hf_mobility_ops ops = {HF_MOBILITY_OPS_VERSION, sizeof ops, "scaled", constant ? HF_MOBILITY_CONSTANT : 0u,
                                 scaled_apply, NULL, NULL, NULL, NULL};
    hf_mobility *mob = NULL;
    hf_stepper *st = NULL;
    assert_int_equal(hf_mobility_create_custom(&mob, &ops, &p, 0.5, hf_system_viscosity(sys)), HF_OK);
    assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 20.0, 0.0, NULL, NULL), HF_OK);
    const size_t m0 = hf_stepper_num_mobility_matrices(st), s0 = hf_stepper_num_steps(st);
    if (constant) assert_int_equal(m0, 1); /* the flag: one matrix for the whole run */
    else assert_true(m0 > s0 / 2); /* absolute motion counts: few reuses (W only, < 1 % of a) */
    /* twice the mobility: the fall speeds up by 2, seen from the next step on */
    const double z0 = hf_system_positions(sys)[2];
    assert_int_equal(scaled_set(mob, 2.0), HF_OK);
    assert_int_equal(hf_stepper_integrate(st, &t, 30.0, 0.0, NULL, NULL), HF_OK);
    const double dz = hf_system_positions(sys)[2] - z0;
    if (constant) { /* exact: free fall at 2 mu0 w over 10 tau */
      const double expect = -2.0 * 0.25 / (6.0 * T_PI * hf_system_viscosity(sys) * 0.5) * 10.0;
      print_message("constant plug-in: %zu matrices in %zu steps; after s = 2, dz %.12g (expected %.12g), %zu matrices\n",
                    m0, s0, dz, expect, hf_stepper_num_mobility_matrices(st));
      assert_true(fabs(dz - expect) < 1e-9);
      assert_int_equal(hf_stepper_num_mobility_matrices(st), 2);
    }
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
}

/* Reuse near contact: the upper fiber presses its middle bead onto the lower
 * one's across a gap that closes from 0.01 d; with reuse on (velocities from
 * the cached matrix while the configuration changes by less than rtol, gaps
 * measured on their own scale) the positions' error against a tight reference
 * stays proportional to rtol, as with reuse off. */
typedef struct run_out {
  double x[6 * NB];
  size_t steps, mats;
} run_out;

static run_out run_contact(double rtol, int reuse, double T) {
  hf_system *sys = two_fibers(1, 0.01);
  assert_int_equal(hf_system_set_force_fn(sys, press, NULL), HF_OK);
  hf_mobility *mob = NULL;
  hf_stepper *st = NULL;
  assert_int_equal(hf_mobility_create(&mob, "multipole", 0.5, hf_system_viscosity(sys)), HF_OK);
  assert_int_equal(hf_stepper_create(&st, "ros34pw2", sys, mob), HF_OK);
  assert_int_equal(hf_stepper_set_tolerances(st, rtol, 1e-2 * rtol), HF_OK);
  assert_int_equal(hf_stepper_set_mobility_reuse(st, reuse), HF_OK);
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, T, 0.0, NULL, NULL), HF_OK);
  run_out r;
  memcpy(r.x, hf_system_positions(sys), sizeof r.x);
  r.steps = hf_stepper_num_steps(st);
  r.mats = hf_stepper_num_mobility_matrices(st);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
  return r;
}

static double closest_gap(const double *x) {
  double m = INFINITY;
  for (int i = 0; i < NB; i++)
    for (int j = NB; j < 2 * NB; j++) {
      const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      m = fmin(m, sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) - 1.0);
    }
  return m;
}

static void test_reuse_near_contact(void **state) {
  (void)state;
  const double T = 20.0;
  const run_out ref = run_contact(1e-10, 0, T);
  print_message("reference (rtol 1e-10, no reuse): %zu steps, closest gap %.3g d at T\n", ref.steps,
                closest_gap(ref.x));
  assert_true(closest_gap(ref.x) < 0.01); /* the gap closed */
  for (double rtol = 1e-5; rtol > 0.5e-8; rtol *= 0.1) {
    const run_out on = run_contact(rtol, 1, T), off = run_contact(rtol, 0, T);
    double e_on, e_off, d;
    max_diff(on.x, ref.x, 6 * NB, &e_on);
    max_diff(off.x, ref.x, 6 * NB, &e_off);
    max_diff(on.x, off.x, 6 * NB, &d);
    print_message("rtol %.0e: error reuse on %.3e (%.2f rtol, %zu matrices / %zu steps), off %.3e (%.2f rtol), on-off %.2e\n",
                  rtol, e_on, e_on / rtol, on.mats, on.steps, e_off, e_off / rtol, d);
    /* measured: error <= 0.45 rtol with and without reuse, on - off <= 6.4e-4 rtol */
    if (!(e_on < 2.0 * rtol)) fail_msg("rtol %g: error %g with reuse is not O(rtol)", rtol, e_on);
    if (!(d < 1e-2 * rtol)) fail_msg("rtol %g: reuse changed the positions by %g", rtol, d);
    if (rtol < 2e-8 && !(on.mats < on.steps / 2)) fail_msg("reuse did not engage (%zu matrices)", on.mats);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_settings_change_drops_matrix),
      cmocka_unit_test(test_plugin_generation_and_constant),
      cmocka_unit_test(test_reuse_near_contact),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
