/* Physics checks: Stokes settling of one bead, S1's mirror symmetry under RP,
 * a straight rod's settling speed, free draining and exact under Rotne–Prager. */
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

static void test_lone_bead_falls_at_stokes_speed(void **state) {
  (void)state;
  const double a = 0.37, eta = 2.1, mg = 0.8;
  const char *models[2] = {"rp", "free"};
  for (int m = 0; m < 2; m++) {
    hf_system *sys;
    hf_mobility *mob;
    hf_stepper *st;
    const double x[3] = {1, 2, 3}, g[3] = {0, 0, -mg};
    hf_system_create(&sys);
    hf_system_set_radius(sys, a);
    hf_system_set_viscosity(sys, eta);
    hf_system_add_fiber(sys, 1, x);
    hf_system_add_constant_force(sys, g);
    hf_mobility_create(&mob, models[m], a, eta);
    hf_stepper_create(&st, "dopri5", sys, mob);
    double t = 0.0;
    assert_int_equal(hf_stepper_integrate(st, &t, 10.0, 0.0, NULL, NULL), HF_OK);
    const double *p = hf_system_positions(sys);
    assert_close(p[2], 3.0 - 10.0 * mg / (6 * T_PI * eta * a), 1e-10);
    assert_close(p[0], 1.0, 1e-14);
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
}

typedef struct sym_check {
  double max_dz, max_dtheta;
} sym_check;

static int watch_symmetry(const hf_system *sys, double t, size_t k, void *ud) {
  (void)t;
  (void)k;
  sym_check *c = ud;
  double dZ, dth;
  hf_pair_separation(sys, 0, 1, NULL, &dZ, &dth);
  c->max_dz = fmax(c->max_dz, fabs(dZ));
  c->max_dtheta = fmax(c->max_dtheta, fabs(dth));
  return 0;
}

static void test_s1_mirror_symmetry_under_rp(void **state) {
  (void)state;
  hf_system *sys;
  hf_mobility *mob;
  hf_stepper *st;
  const double c1[3] = {0, 0, 0}, c2[3] = {0, -4, 0}, th = 110 * T_PI / 180;
  hf_system_create(&sys);
  hf_system_add_straight_fiber(sys, c1, th, 0, 4, 1.01);
  hf_system_add_straight_fiber(sys, c2, th, 0, 4, 1.01);
  t_paper_material(sys);
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  hf_stepper_create(&st, "dopri5", sys, mob);
  /* At rtol 1e-6 dopri5 runs at its stability limit set by the stiff FENE bonds
   * (the step count hardly changes with the tolerance there), and round-off in the
   * marginally damped bond modes leaks into the mirror-odd slow modes (~1e-7 in dZ).
   * At rtol 1e-8 the steps are accuracy-limited and the symmetry holds to round-off. */
  hf_stepper_set_tolerances(st, 1e-8, 1e-10);
  sym_check c = {0, 0};
  double t = 0.0;
  assert_int_equal(hf_stepper_integrate(st, &t, 1000.0, 1.0, watch_symmetry, &c), HF_OK);
  if (!(c.max_dz <= 1e-10 && c.max_dtheta <= 1e-10))
    fail_msg("S1 symmetry broken: max |dZ| = %.3g, max |dtheta| = %.3g", c.max_dz, c.max_dtheta);
  /* and the fibers did fall and tumble */
  double cen[3];
  hf_fiber_centre(sys, 0, cen);
  assert_true(cen[2] < -100.0);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* A horizontal straight rod of N = 4 beads, bonds b = 1.01 (radius a = 0.5,
 * viscosity 1/pi, weight w = 0.25 a bead): with free draining it falls at one bead's
 * speed w/(6 pi eta a); under Rotne–Prager at the exact sum of the RPY tensor.
 * Every pair is separated (k b > 2a) and perpendicular to gravity, where the RPY
 * tensor's zz entry is (1 + 2a^2/(3 r^2))/(8 pi eta r); the bonds' forces are along
 * the rod and move no bead vertically. So the mean vertical speed is
 *   w [1/(6 pi eta a) + (1/N) sum_{k=1}^{N-1} 2 (N - k) (1 + 2a^2/(3 (k b)^2))/(8 pi eta k b)]. */
static void test_rod_settling_speed_exact(void **state) {
  (void)state;
  const char *models[2] = {"free", "rp"};
  double speed[2];
  for (int m = 0; m < 2; m++) {
    hf_system *sys;
    hf_mobility *mob;
    const double c[3] = {0, 0, 0};
    hf_system_create(&sys);
    hf_system_add_straight_fiber(sys, c, T_PI / 2, 0, 4, 1.01);
    t_paper_material(sys);
    hf_mobility_create(&mob, models[m], 0.5, 1 / T_PI);
    double f[12], u[12];
    hf_system_forces(sys, 0, NULL, f);
    const double *x = hf_system_positions(sys);
    for (int i = 0; i < 4; i++) { /* the geometry and forces the exact sum assumes */
      assert_close(x[3 * i + 1], 0.0, 1e-15);
      assert_close(x[3 * i + 2], 0.0, 1e-15);
      assert_close(f[3 * i + 2], -0.25, 1e-15);
      if (i > 0) assert_close(x[3 * i] - x[3 * i - 3], 1.01, 1e-14);
    }
    hf_mobility_apply(mob, 4, x, f, u);
    speed[m] = -(u[2] + u[5] + u[8] + u[11]) / 4;
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  const double N = 4, b = 1.01, a = 0.5, eta = 1 / T_PI, w = 0.25;
  const double one = w / (6 * T_PI * eta * a); /* = 1/12 */
  double pairs = 0.0;
  for (int k = 1; k < N; k++) {
    const double r = k * b;
    pairs += 2 * (N - k) * (1 + 2 * a * a / (3 * r * r)) / (8 * T_PI * eta * r);
  }
  /* 0.158679531305852; the library agrees to 2e-16 relative */
  const double exact = w * (1 / (6 * T_PI * eta * a) + pairs / N);
  assert_close(speed[0], one, 1e-14);
  assert_close(speed[1], exact, 1e-12 * exact);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lone_bead_falls_at_stokes_speed),
      cmocka_unit_test(test_s1_mirror_symmetry_under_rp),
      cmocka_unit_test(test_rod_settling_speed_exact),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
