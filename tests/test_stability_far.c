/* Stability suite, cases 8 and 9 of the issue (Rotne-Prager, shortened for CI):
 * S1's mirror symmetry over a long run, and two fibers 1000 d apart that move as
 * isolated fibers plus the partner's far-field Stokeslet drift. */
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

typedef struct sym {
  double dz, dth;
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
  return 0;
}

/* Case 8: S1 keeps its mirror symmetry (dZ = 0, theta1 = theta2) to 1e-9. */
static void test_s1_symmetry_long(void **state) {
  (void)state;
  hf_system *sys = t_paper_pair(-4.0, 110.0);
  hf_mobility *mob;
  hf_stepper *st;
  hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
  hf_stepper_create(&st, "dopri5", sys, mob);
  hf_stepper_set_tolerances(st, 1e-8, 1e-10);
  sym s = {0, 0};
  double t = 0;
  assert_int_equal(hf_stepper_integrate(st, &t, 4000.0, 10.0, watch, &s), HF_OK);
  if (!(s.dz <= 1e-9 && s.dth <= 1e-9)) fail_msg("S1 symmetry over 4000 tau: |dZ| %.3g, |dtheta| %.3g", s.dz, s.dth);
  hf_stepper_destroy(&st);
  hf_mobility_destroy(&mob);
  hf_system_destroy(&sys);
}

/* Case 9: fibers 1000 d apart move as isolated fibers plus the partner's
 * Stokeslet drift F/(8 pi eta r) = 1/(8 * 1000) = 1.25e-4 d/tau downwards
 * (F = N m g = 1, pi eta = 1, r perpendicular to F). */
static void test_far_apart(void **state) {
  (void)state;
  const double T = 1500.0;
  double z_pair, z_alone;
  for (int pass = 0; pass < 2; pass++) {
    hf_system *sys = t_paper_pair(pass == 0 ? 1000.0 : 0.0, 110.0);
    hf_mobility *mob;
    hf_stepper *st;
    hf_mobility_create(&mob, "rp", 0.5, 1 / T_PI);
    hf_stepper_create(&st, "dopri5", sys, mob);
    hf_stepper_set_tolerances(st, 1e-8, 1e-10);
    double t = 0;
    assert_int_equal(hf_stepper_integrate(st, &t, T, 0.0, NULL, NULL), HF_OK);
    double c[3];
    hf_fiber_centre(sys, 0, c);
    if (pass == 0)
      z_pair = c[2];
    else
      z_alone = c[2];
    hf_stepper_destroy(&st);
    hf_mobility_destroy(&mob);
    hf_system_destroy(&sys);
  }
  const double drift = -1.0 / (8.0 * 1000.0) * T; /* -0.1875 d */
  if (!(fabs((z_pair - z_alone) - drift) <= 1e-2))
    fail_msg("far pair: extra fall %.5g d, Stokeslet drift %.5g d", z_pair - z_alone, drift);
  assert_true(fabs(z_pair - z_alone) > 0.1); /* the drift is there, not just noise */
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_s1_symmetry_long),
      cmocka_unit_test(test_far_apart),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
