/* Potentials: analytic forces against central finite differences of the
 * energy, rigid-motion invariance, the finite-extension window. */
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

/* Forces against -dU/dx by central differences with step h. */
static double max_fd_error(hf_system *sys, const double *x0, double h, double *fbig) {
  const size_t n3 = 3 * hf_system_num_beads(sys);
  double *x = malloc(n3 * sizeof *x), *f = malloc(n3 * sizeof *f);
  memcpy(x, x0, n3 * sizeof *x);
  assert_int_equal(hf_system_forces(sys, 0.0, x, f), HF_OK);
  double err = 0.0, big = 0.0;
  for (size_t i = 0; i < n3; i++) {
    double up, dn;
    x[i] = x0[i] + h;
    assert_int_equal(hf_system_energy(sys, x, &up), HF_OK);
    x[i] = x0[i] - h;
    assert_int_equal(hf_system_energy(sys, x, &dn), HF_OK);
    x[i] = x0[i];
    const double fd = -(up - dn) / (2 * h);
    err = fmax(err, fabs(fd - f[i]));
    big = fmax(big, fabs(f[i]));
  }
  if (fbig) *fbig = big;
  free(x);
  free(f);
  return err;
}

/* A fiber whose bonds have lengths l0 (1 + eps_n) and bending angles beta_n. */
static void bent_chain(size_t n, double l0, const double *eps, const double *beta, double *x) {
  double dir[3] = {1, 0, 0}, p[3] = {0.3, -0.2, 0.1};
  memcpy(x, p, sizeof p);
  for (size_t b = 0; b + 1 < n; b++) {
    if (b > 0) { /* rotate dir by beta about an axis that twists along the chain */
      const double ax[3] = {0.0, cos(0.7 * (double)b), sin(0.7 * (double)b)};
      double c = cos(beta[b - 1]), s = sin(beta[b - 1]);
      double d = ax[0] * dir[0] + ax[1] * dir[1] + ax[2] * dir[2];
      double cr[3] = {ax[1] * dir[2] - ax[2] * dir[1], ax[2] * dir[0] - ax[0] * dir[2],
                      ax[0] * dir[1] - ax[1] * dir[0]};
      for (int k = 0; k < 3; k++) dir[k] = dir[k] * c + cr[k] * s + ax[k] * d * (1 - c);
      double nn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
      for (int k = 0; k < 3; k++) dir[k] /= nn;
    }
    for (int k = 0; k < 3; k++) p[k] += l0 * (1 + eps[b]) * dir[k];
    memcpy(x + 3 * (b + 1), p, sizeof p);
  }
}

static hf_system *chain_system(size_t n, const double *x) {
  hf_system *sys;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, n, x), HF_OK);
  return sys;
}

static void test_fene_forces_fd(void **state) {
  (void)state;
  const double l0 = 1.01, delta = 0.01;
  /* bonds at rest, stretched, compressed, and at 0.99 of the window */
  const double eps[4] = {0.0, 0.004 / l0, -0.006 / l0, 0.0099 / l0}, beta[3] = {0.3, 0.2, 0.1};
  double x[15];
  bent_chain(5, l0, eps, beta, x);
  hf_system *sys = chain_system(5, x);
  assert_int_equal(hf_system_add_fene(sys, 14.544, l0, delta), HF_OK);
  double fm;
  double err = max_fd_error(sys, x, 1e-7, &fm);
  assert_true(fm > 1.0);
  assert_true(err <= 1e-6 * fm);
  hf_system_destroy(&sys);
}

static void test_fene_is_harmonic_near_rest(void **state) {
  (void)state;
  /* two beads, bond l0 + s: force k s / (1 - (s/delta)^2) exactly */
  const double l0 = 1.01, delta = 0.01, k = 14.544;
  for (double s = -0.009; s <= 0.009; s += 0.003) {
    const double x[6] = {0, 0, 0, 0, 0, l0 + s};
    hf_system *sys = chain_system(2, x);
    hf_system_add_fene(sys, k, l0, delta);
    double f[6];
    assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_OK);
    const double expect = k * s / (1 - (s / delta) * (s / delta));
    assert_close(f[2], expect, 1e-9 * fabs(expect) + 1e-13);
    assert_close(f[5], -expect, 1e-9 * fabs(expect) + 1e-13);
    double U;
    hf_system_energy(sys, NULL, &U);
    assert_close(U, -0.5 * k * delta * delta * log(1 - (s / delta) * (s / delta)), 1e-14);
    hf_system_destroy(&sys);
  }
}

static void test_fene_window_error(void **state) {
  (void)state;
  const double l0 = 1.01, delta = 0.01;
  const double lengths[4] = {l0 + delta, l0 - delta, l0 + 0.5, 0.2};
  for (int i = 0; i < 4; i++) {
    const double x[9] = {0, 0, 0, 0, 0, l0, 0, 0, l0 + lengths[i]};
    hf_system *sys = chain_system(3, x);
    hf_system_add_fene(sys, 14.544, l0, delta);
    double f[9], U;
    assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_EDOMAIN);
    const char *msg;
    assert_int_equal(hf_system_last_error(sys, &msg), HF_EDOMAIN);
    assert_non_null(strstr(msg, "bond 2-3 of fiber 1")); /* from 1 */
    assert_int_equal(hf_system_energy(sys, NULL, &U), HF_EDOMAIN);
    hf_system_destroy(&sys);
  }
}

static void test_zero_stiffness_not_evaluated(void **state) {
  (void)state;
  /* a FENE term with k = 0 is inert: even a bond far outside its window is no error */
  const double x[6] = {0, 0, 0, 0, 0, 3.0};
  hf_system *sys = chain_system(2, x);
  hf_system_add_fene(sys, 0.0, 1.01, 0.01);
  hf_system_add_bending(sys, 0.0, 1.01);
  double f[6] = {1, 1, 1, 1, 1, 1};
  assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_OK);
  for (int i = 0; i < 6; i++) assert_true(f[i] == 0.0);
  hf_system_destroy(&sys);
}

static void test_harmonic_forces_fd(void **state) {
  (void)state;
  const double eps[3] = {0.1, -0.2, 0.05}, beta[2] = {1.0, 2.0};
  double x[12];
  bent_chain(4, 1.0, eps, beta, x);
  hf_system *sys = chain_system(4, x);
  hf_system_add_harmonic(sys, 3.0, 1.0);
  double fm;
  assert_true(max_fd_error(sys, x, 1e-6, &fm) <= 1e-7 * fm);
  hf_system_destroy(&sys);
}

static void bending_fd_case(double b1, double b2, double h, double rel) {
  const double eps[3] = {0.003, -0.002, 0.001}, beta[2] = {b1, b2};
  double x[12];
  bent_chain(4, 1.01, eps, beta, x);
  hf_system *sys = chain_system(4, x);
  hf_system_add_bending(sys, 0.91809, 1.01);
  double fm;
  double err = max_fd_error(sys, x, h, &fm);
  if (!(err <= rel * fm + 1e-9))
    fail_msg("bending beta = (%g, %g): fd error %.3g, max force %.3g", b1, b2, err, fm);
  hf_system_destroy(&sys);
}

static void test_bending_forces_fd(void **state) {
  (void)state;
  bending_fd_case(0.3, 0.7, 1e-6, 1e-7);
  bending_fd_case(1.5, 2.5, 1e-6, 1e-7);
  bending_fd_case(1e-3, 2e-3, 1e-8, 1e-5); /* near straight */
  bending_fd_case(3.1, 3.0, 1e-7, 1e-6);   /* near pi */
}

static void test_bending_straight_chain(void **state) {
  (void)state;
  /* an exactly straight chain: beta = 0, zero force, zero energy, no NaN */
  const double x[12] = {0, 0, 0, 1.01, 0, 0, 2.02, 0, 0, 3.03, 0, 0};
  hf_system *sys = chain_system(4, x);
  hf_system_add_bending(sys, 0.91809, 1.01);
  double f[12], U;
  assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_OK);
  for (int i = 0; i < 12; i++) assert_true(f[i] == 0.0);
  assert_int_equal(hf_system_energy(sys, NULL, &U), HF_OK);
  assert_true(U == 0.0);
  /* small transverse displacement of the middle bead: restoring force, linear in it,
   * matching the harmonic limit U = (A/2l0) (beta1^2 + beta2^2), beta ~ 2 y / l */
  const double y = 1e-6;
  double xb[12];
  memcpy(xb, x, sizeof xb);
  xb[4] = y;
  hf_system_set_positions(sys, xb);
  assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_OK);
  /* bead 1 displaced by y: beta_1 ~ 2y/l, beta_2 ~ y/l: dU/dy = (A/l0)(2*2/l^2 + 1/l^2) y */
  const double expect = -(0.91809 / 1.01) * 5.0 / (1.01 * 1.01) * y;
  assert_close(f[4], expect, 1e-6 * fabs(expect));
  hf_system_destroy(&sys);
}

static void rotate(const double *R, const double *v, double *out) {
  for (int i = 0; i < 3; i++) out[i] = R[3 * i] * v[0] + R[3 * i + 1] * v[1] + R[3 * i + 2] * v[2];
}

static void test_rigid_motion_invariance(void **state) {
  (void)state;
  const double eps[5] = {0.004 / 1.01, -0.003 / 1.01, 0.001, 0.0, -0.002}, beta[4] = {0.4, 1.2, 0.05, 2.2};
  double x[18], y[18];
  bent_chain(6, 1.01, eps, beta, x);
  /* rotation about (1,2,3)/|.| by 0.9 rad, then translation */
  double ax[3] = {1, 2, 3}, nn = sqrt(14.0), c = cos(0.9), s = sin(0.9), R[9];
  for (int k = 0; k < 3; k++) ax[k] /= nn;
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double e = 0;
      for (int k = 0; k < 3; k++) {
        /* Levi-Civita: e_{ikj} */
        int p = (i == k || k == j || i == j) ? 0 : (((k - i + 3) % 3 == 1) ? 1 : -1);
        e += p * ax[k];
      }
      R[3 * i + j] = c * (i == j) + (1 - c) * ax[i] * ax[j] - s * e;
    }
  for (int b = 0; b < 6; b++) {
    rotate(R, x + 3 * b, y + 3 * b);
    y[3 * b] += 10;
    y[3 * b + 1] -= 3;
    y[3 * b + 2] += 7;
  }
  hf_system *s1 = chain_system(6, x), *s2 = chain_system(6, y);
  hf_system *sys[2] = {s1, s2};
  for (int k = 0; k < 2; k++) {
    hf_system_add_fene(sys[k], 14.544, 1.01, 0.01);
    hf_system_add_bending(sys[k], 0.91809, 1.01);
  }
  double U1, U2, f1[18], f2[18];
  hf_system_energy(s1, NULL, &U1);
  hf_system_energy(s2, NULL, &U2);
  assert_close(U1, U2, 1e-12 * fabs(U1));
  hf_system_forces(s1, 0, NULL, f1);
  hf_system_forces(s2, 0, NULL, f2);
  double fsum[3] = {0, 0, 0}, tsum[3] = {0, 0, 0};
  for (int b = 0; b < 6; b++) {
    double rf[3];
    rotate(R, f1 + 3 * b, rf);
    for (int k = 0; k < 3; k++) assert_close(rf[k], f2[3 * b + k], 1e-9);
    const double *p = x + 3 * b, *f = f1 + 3 * b;
    for (int k = 0; k < 3; k++) fsum[k] += f[k];
    tsum[0] += p[1] * f[2] - p[2] * f[1];
    tsum[1] += p[2] * f[0] - p[0] * f[2];
    tsum[2] += p[0] * f[1] - p[1] * f[0];
  }
  /* internal forces: no net force, no net torque */
  for (int k = 0; k < 3; k++) {
    assert_close(fsum[k], 0.0, 1e-10);
    assert_close(tsum[k], 0.0, 1e-10);
  }
  hf_system_destroy(&s1);
  hf_system_destroy(&s2);
}

static void test_constant_force_and_list(void **state) {
  (void)state;
  const double x[6] = {0, 0, 1, 0, 0, 2.01};
  hf_system *sys = chain_system(2, x);
  const double g[3] = {0, 0, -0.25}, bad[3] = {0, NAN, 0};
  assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
  assert_int_equal(hf_system_add_constant_force(sys, bad), HF_EINVAL);
  assert_int_equal(hf_system_add_fene(sys, -1.0, 1.01, 0.01), HF_EINVAL);
  assert_int_equal(hf_system_add_fene(sys, 1.0, 1.01, 2.0), HF_EINVAL);
  assert_int_equal(hf_system_add_bending(sys, 1.0, 0.0), HF_EINVAL);
  assert_int_equal(hf_system_add_harmonic(sys, INFINITY, 1.0), HF_EINVAL);
  assert_int_equal(hf_system_num_potentials(sys), 1);
  double f[6], U;
  hf_system_forces(sys, 0, NULL, f);
  assert_true(f[2] == -0.25 && f[5] == -0.25 && f[0] == 0.0);
  hf_system_energy(sys, NULL, &U);
  assert_close(U, 0.25 * (1 + 2.01), 1e-15);
  hf_system_add_constant_force(sys, g); /* forces compose */
  hf_system_forces(sys, 0, NULL, f);
  assert_true(f[2] == -0.5);
  assert_int_equal(hf_system_clear_potentials(sys), HF_OK);
  assert_int_equal(hf_system_num_potentials(sys), 0);
  hf_system_destroy(&sys);
}

static int nan_force(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t; (void)x; (void)ud;
  f[3 * n - 1] = NAN;
  return 0;
}
static int smaller_step(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t; (void)n; (void)x; (void)f; (void)ud;
  return 1;
}
static int stop_now(double t, size_t n, const double *x, double *f, void *ud) {
  (void)t; (void)n; (void)x; (void)f; (void)ud;
  return -3;
}
static int add_one(double t, size_t n, const double *x, double *f, void *ud) {
  (void)x;
  *(int *)ud += 1;
  for (size_t i = 0; i < 3 * n; i++) f[i] += t;
  return 0;
}

static void test_user_callback(void **state) {
  (void)state;
  const double x[6] = {0, 0, 0, 1, 0, 0};
  hf_system *sys = chain_system(2, x);
  double f[6];
  int calls = 0;
  hf_system_set_force_fn(sys, add_one, &calls);
  assert_int_equal(hf_system_forces(sys, 2.0, NULL, f), HF_OK);
  assert_int_equal(calls, 1);
  assert_true(f[4] == 2.0);
  hf_system_set_force_fn(sys, nan_force, NULL);
  assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_EDOMAIN);
  hf_system_set_force_fn(sys, smaller_step, NULL);
  assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_ESTEP);
  hf_system_set_force_fn(sys, stop_now, NULL);
  assert_int_equal(hf_system_forces(sys, 0, NULL, f), HF_EUSER);
  hf_system_destroy(&sys);
}

/* Contact repulsion between fibers: forces against finite differences of the
 * energy, the force at contact, no force within a fiber, Jacobian against
 * finite differences of the forces. */
static void test_contact_repulsion(void **state) {
  (void)state;
  hf_system *sys;
  hf_system_create(&sys); /* radius 0.5 */
  const double c1[3] = {0, 0, 0}, c2[3] = {0.1, 0.3, 1.004};
  hf_system_add_straight_fiber(sys, c1, 1.5, 0.2, 3, 1.01);
  hf_system_add_straight_fiber(sys, c2, 1.6, -0.3, 3, 1.01);
  assert_int_equal(hf_system_add_contact_repulsion(sys, 1.0, 0.01), HF_OK);
  assert_int_equal(hf_system_add_contact_repulsion(sys, -1.0, 0.01), HF_EINVAL);
  assert_int_equal(hf_system_add_contact_repulsion(sys, 1.0, 0.0), HF_EINVAL);
  double x[18];
  memcpy(x, hf_system_positions(sys), sizeof x);
  double fm;
  const double err = max_fd_error(sys, x, 1e-8, &fm);
  assert_true(fm > 0.1);
  if (!(err <= 1e-5 * fm)) fail_msg("repulsion: fd error %.3g, max force %.3g", err, fm);
  /* Jacobian vs central differences of the forces */
  double J[324], fp[18], fmn[18], xx[18];
  assert_int_equal(hf_system_force_jacobian(sys, x, J), HF_OK);
  double jerr = 0, jmax = 0;
  for (int q = 0; q < 18; q++) {
    memcpy(xx, x, sizeof xx);
    xx[q] += 1e-7;
    hf_system_forces(sys, 0, xx, fp);
    xx[q] -= 2e-7;
    hf_system_forces(sys, 0, xx, fmn);
    for (int r = 0; r < 18; r++) {
      const double fd = (fp[r] - fmn[r]) / 2e-7;
      jerr = fmax(jerr, fabs(fd - J[r * 18 + q]));
      jmax = fmax(jmax, fabs(fd));
    }
  }
  if (!(jerr <= 1e-5 * jmax)) fail_msg("repulsion Jacobian: fd error %.3g of %.3g", jerr, jmax);
  hf_system_destroy(&sys);
  /* two single beads at contact + g: force F0 exp(-g/lambda) along the line */
  hf_system_create(&sys);
  const double a[3] = {0, 0, 0}, b[3] = {0, 0, 1.003};
  hf_system_add_fiber(sys, 1, a);
  hf_system_add_fiber(sys, 1, b);
  hf_system_add_contact_repulsion(sys, 2.0, 0.01);
  double f[6];
  hf_system_forces(sys, 0, NULL, f);
  assert_close(f[5], 2.0 * exp(-0.3), 1e-12);
  assert_close(f[2], -2.0 * exp(-0.3), 1e-12);
  hf_system_destroy(&sys);
  /* beads of the same fiber do not repel */
  hf_system_create(&sys);
  const double chain[6] = {0, 0, 0, 0, 0, 1.001};
  hf_system_add_fiber(sys, 2, chain);
  hf_system_add_contact_repulsion(sys, 2.0, 0.01);
  hf_system_forces(sys, 0, NULL, f);
  for (int i = 0; i < 6; i++) assert_true(f[i] == 0.0);
  hf_system_destroy(&sys);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fene_forces_fd),        cmocka_unit_test(test_fene_is_harmonic_near_rest),
      cmocka_unit_test(test_fene_window_error),     cmocka_unit_test(test_zero_stiffness_not_evaluated),
      cmocka_unit_test(test_harmonic_forces_fd),    cmocka_unit_test(test_bending_forces_fd),
      cmocka_unit_test(test_bending_straight_chain), cmocka_unit_test(test_rigid_motion_invariance),
      cmocka_unit_test(test_constant_force_and_list), cmocka_unit_test(test_user_callback),
      cmocka_unit_test(test_contact_repulsion),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
