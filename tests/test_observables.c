/* Observables: hand-computed cases and every branch of theta~. */
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

static hf_system *two_beads(const double *a, const double *b) {
  hf_system *s;
  hf_system_create(&s);
  const double x[6] = {a[0], a[1], a[2], b[0], b[1], b[2]};
  hf_system_add_fiber(s, 2, x);
  return s;
}

/* theta~ of the fiber with end-to-end vector v */
static int tt_of(double vx, double vy, double vz, double *tt) {
  const double a[3] = {0, 0, 0}, b[3] = {vx, vy, vz};
  hf_system *s = two_beads(a, b);
  int rc = hf_fiber_theta_tilde(s, 0, tt);
  hf_system_destroy(&s);
  return rc;
}

/* The paper's branch formula: atan(sin th cos ph / cos th), +180 deg when
 * cos ph cos th < 0, 90 deg when th = 90 deg, modulo 180 deg. */
static double paper_tt(double th, double ph) {
  if (fabs(cos(th)) < 1e-300) return T_PI / 2;
  double v = atan(sin(th) * cos(ph) / cos(th));
  if (cos(ph) * cos(th) < 0) v += T_PI;
  v = fmod(v, T_PI);
  if (v < 0) v += T_PI;
  return v;
}

static void test_theta_tilde_branches(void **state) {
  (void)state;
  double tt;
  /* in the xz plane, each quadrant */
  assert_int_equal(tt_of(1, 0, 1, &tt), HF_OK);
  assert_close(tt, T_PI / 4, 1e-15);
  assert_int_equal(tt_of(1, 0, -1, &tt), HF_OK);
  assert_close(tt, 3 * T_PI / 4, 1e-15);
  assert_int_equal(tt_of(-1, 0, -1, &tt), HF_OK); /* same line as (1,0,1): mod 180 */
  assert_close(tt, T_PI / 4, 1e-15);
  assert_int_equal(tt_of(-1, 0, 1, &tt), HF_OK);
  assert_close(tt, 3 * T_PI / 4, 1e-15);
  /* horizontal along x: 90 deg, both signs */
  assert_int_equal(tt_of(2, 0, 0, &tt), HF_OK);
  assert_close(tt, T_PI / 2, 1e-15);
  assert_int_equal(tt_of(-2, 0, 0, &tt), HF_OK);
  assert_close(tt, T_PI / 2, 1e-15);
  /* vertical, and v in the yz plane (cos phi = 0): projection vertical, 0 */
  assert_int_equal(tt_of(0, 0, 1, &tt), HF_OK);
  assert_close(tt, 0.0, 0.0);
  assert_int_equal(tt_of(0, 0, -1, &tt), HF_OK);
  assert_close(tt, 0.0, 0.0);
  assert_int_equal(tt_of(0, 3, 1, &tt), HF_OK);
  assert_close(tt, 0.0, 0.0);
  /* along y: undefined, output untouched */
  tt = 42.0;
  assert_int_equal(tt_of(0, 1, 0, &tt), HF_EUNDEFINED);
  assert_true(tt == 42.0);
  /* always in [0, pi) and equal to the paper's branch formula */
  uint64_t seed = 7;
  for (int i = 0; i < 1000; i++) {
    const double th = T_PI * t_rand(&seed), ph = 2 * T_PI * (t_rand(&seed) - 0.5);
    assert_int_equal(tt_of(sin(th) * cos(ph), sin(th) * sin(ph), cos(th), &tt), HF_OK);
    assert_true(tt >= 0 && tt < T_PI);
    double p = paper_tt(th, ph);
    if (fabs(p - T_PI) < 1e-12) p = 0; /* mod pi at the seam */
    assert_close(tt, p, 1e-10);
  }
}

static void test_angles(void **state) {
  (void)state;
  hf_system *s;
  hf_system_create(&s);
  const double c[3] = {1, 2, 3};
  const double th = 110 * T_PI / 180, ph = -45 * T_PI / 180;
  hf_system_add_straight_fiber(s, c, th, ph, 4, 1.01);
  double theta, phi, cen[3], v[3];
  assert_int_equal(hf_fiber_angles(s, 0, &theta, &phi), HF_OK);
  assert_close(theta, th, 1e-14);
  assert_close(phi, ph, 1e-14);
  hf_fiber_centre(s, 0, cen);
  for (int k = 0; k < 3; k++) assert_close(cen[k], c[k], 1e-14);
  hf_fiber_end_to_end(s, 0, v);
  assert_close(sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]), 3 * 1.01, 1e-14);
  /* docs/model.md §5: bead n at c + (n - (N+1)/2) l0 u */
  size_t first, count;
  hf_system_fiber_range(s, 0, &first, &count);
  assert_int_equal(count, 4);
  const double *x = hf_system_positions(s);
  assert_close(x[0], c[0] - 1.5 * 1.01 * sin(th) * cos(ph), 1e-14);
  assert_close(x[11], c[2] + 1.5 * 1.01 * cos(th), 1e-14);
  /* phi = 180 deg maps to +pi (range (-pi, pi]) */
  const double a[3] = {0, 0, 0}, b[3] = {-1, 0, 0.5};
  hf_system *s2 = two_beads(a, b);
  hf_fiber_angles(s2, 0, &theta, &phi);
  assert_close(phi, T_PI, 0.0);
  hf_system_destroy(&s2);
  /* one-bead fiber: undefined orientation */
  hf_system_add_fiber(s, 1, c);
  assert_int_equal(hf_fiber_angles(s, 1, &theta, &phi), HF_EUNDEFINED);
  assert_int_equal(hf_fiber_angles(s, 7, &theta, &phi), HF_EDIM);
  hf_system_destroy(&s);
}

static void test_pair_observables(void **state) {
  (void)state;
  hf_system *s;
  hf_system_create(&s);
  const double c1[3] = {0, 0, 0}, c2[3] = {3, -4, 1.5};
  hf_system_add_straight_fiber(s, c1, 100 * T_PI / 180, 0, 4, 1.0);
  hf_system_add_straight_fiber(s, c2, 60 * T_PI / 180, 0, 4, 1.0);
  double dH, dZ, dth, dend;
  assert_int_equal(hf_pair_separation(s, 0, 1, &dH, &dZ, &dth), HF_OK);
  assert_close(dH, 5.0, 1e-14);
  assert_close(dZ, -1.5, 1e-14);
  assert_close(dth, 40 * T_PI / 180, 1e-14);
  /* end beads by hand: fiber 1 ends at -+1.5 u1, fiber 2 at c2 -+1.5 u2 */
  const double *x = hf_system_positions(s);
  double best = INFINITY;
  for (int i = 0; i < 2; i++)
    for (int j = 0; j < 2; j++) {
      const double *p = x + 3 * (i ? 3 : 0), *q = x + 3 * (4 + (j ? 3 : 0));
      best = fmin(best, sqrt((p[0] - q[0]) * (p[0] - q[0]) + (p[1] - q[1]) * (p[1] - q[1]) + (p[2] - q[2]) * (p[2] - q[2])));
    }
  assert_int_equal(hf_pair_end_distance(s, 0, 1, &dend), HF_OK);
  assert_close(dend, best, 1e-15);
  hf_system_destroy(&s);
}

static void test_aligned_residuals(void **state) {
  (void)state;
  hf_system *s;
  double r[4];
  /* the aligned configuration: parallel horizontal fibers side by side at equal height */
  hf_system_create(&s);
  const double c1[3] = {0, 0, 0}, c2[3] = {0, 1, 0}, c3[3] = {1, 1, 1};
  hf_system_add_straight_fiber(s, c1, T_PI / 2, 0, 4, 1.01);
  hf_system_add_straight_fiber(s, c2, T_PI / 2, 0, 4, 1.01);
  assert_int_equal(hf_pair_aligned_residuals(s, 0, 1, r), HF_OK);
  for (int k = 0; k < 4; k++) assert_close(r[k], 0.0, 1e-15);
  hf_system_destroy(&s);
  /* tilted, displaced: residuals by hand */
  hf_system_create(&s);
  hf_system_add_straight_fiber(s, c1, T_PI / 2, 0, 2, 1.0);      /* v1 = (1,0,0) */
  hf_system_add_straight_fiber(s, c3, T_PI / 4, T_PI / 2, 2, 1.0); /* v2 = (0,1,1)/sqrt2 */
  assert_int_equal(hf_pair_aligned_residuals(s, 0, 1, r), HF_OK);
  assert_close(r[0], 1.0, 1e-14);              /* perpendicular */
  assert_close(r[1], 1 / sqrt(2.0), 1e-14);    /* v2 tilted by 45 deg */
  assert_close(r[2], fmax(1 / sqrt(3.0), 2 / sqrt(6.0)), 1e-14);
  assert_close(r[3], 1 / sqrt(3.0), 1e-14);
  hf_system_destroy(&s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_theta_tilde_branches), cmocka_unit_test(test_angles),
      cmocka_unit_test(test_pair_observables), cmocka_unit_test(test_aligned_residuals),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
