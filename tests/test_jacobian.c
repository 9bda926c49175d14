/* The analytic force Jacobian against central finite differences of the
 * analytic forces; symmetry; translation and rotation invariance; the
 * Jacobian-vector product against the dense matrix; errors. */
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

/* A chain of n beads with bond lengths l0 (1 + eps_b) and bending angles beta_b
 * (the twist axis turns along the chain, so the chain is not planar). */
static void chain(size_t n, double l0, const double *eps, const double *beta, double *x) {
  double dir[3] = {0.6, 0.0, 0.8}, p[3] = {0.3, -0.2, 0.1};
  memcpy(x, p, sizeof p);
  for (size_t b = 0; b + 1 < n; b++) {
    if (b > 0) {
      double ax[3] = {cos(0.9 * (double)b), sin(0.9 * (double)b), 0.3};
      double d = ax[0] * dir[0] + ax[1] * dir[1] + ax[2] * dir[2]; /* make ax _|_ dir */
      for (int k = 0; k < 3; k++) ax[k] -= d * dir[k];
      double na = sqrt(ax[0] * ax[0] + ax[1] * ax[1] + ax[2] * ax[2]);
      for (int k = 0; k < 3; k++) ax[k] /= na;
      const double c = cos(beta[b - 1]), s = sin(beta[b - 1]);
      double cr[3] = {ax[1] * dir[2] - ax[2] * dir[1], ax[2] * dir[0] - ax[0] * dir[2],
                      ax[0] * dir[1] - ax[1] * dir[0]};
      for (int k = 0; k < 3; k++) dir[k] = dir[k] * c + cr[k] * s;
    }
    for (int k = 0; k < 3; k++) p[k] += l0 * (1 + eps[b]) * dir[k];
    memcpy(x + 3 * (b + 1), p, sizeof p);
  }
}

/* max |J - J_fd| / max(|J|, 1) with central differences of step h. */
static double fd_error(hf_system *sys, const double *x0, double h, double *Jout) {
  const size_t n3 = 3 * hf_system_num_beads(sys);
  double *J = malloc(n3 * n3 * sizeof *J), *x = malloc(n3 * sizeof *x);
  double *fp = malloc(n3 * sizeof *fp), *fm = malloc(n3 * sizeof *fm);
  assert_int_equal(hf_system_force_jacobian(sys, x0, J), HF_OK);
  memcpy(x, x0, n3 * sizeof *x);
  double err = 0.0, big = 1.0;
  for (size_t j = 0; j < n3; j++) {
    x[j] = x0[j] + h;
    assert_int_equal(hf_system_forces(sys, 0.0, x, fp), HF_OK);
    x[j] = x0[j] - h;
    assert_int_equal(hf_system_forces(sys, 0.0, x, fm), HF_OK);
    x[j] = x0[j];
    for (size_t i = 0; i < n3; i++) {
      const double fd = (fp[i] - fm[i]) / (2 * h);
      err = fmax(err, fabs(fd - J[i * n3 + j]));
      big = fmax(big, fabs(J[i * n3 + j]));
    }
  }
  if (Jout) memcpy(Jout, J, n3 * n3 * sizeof *J);
  free(J);
  free(x);
  free(fp);
  free(fm);
  return err / big;
}

static hf_system *make(size_t n, const double *x, int kind) {
  hf_system *sys;
  assert_int_equal(hf_system_create(&sys), HF_OK);
  assert_int_equal(hf_system_add_fiber(sys, n, x), HF_OK);
  const double g[3] = {0.1, -0.2, -0.25};
  if (kind & 1) assert_int_equal(hf_system_add_fene(sys, 14.544, 1.01, 0.01), HF_OK);
  if (kind & 2) assert_int_equal(hf_system_add_harmonic(sys, 3.0, 1.01), HF_OK);
  if (kind & 4) assert_int_equal(hf_system_add_bending(sys, 0.91809, 1.01), HF_OK);
  if (kind & 8) assert_int_equal(hf_system_add_constant_force(sys, g), HF_OK);
  return sys;
}

static void check_fd(size_t n, const double *eps, const double *beta, int kind, double h,
                     double tol, const char *what) {
  double *x = malloc(3 * n * sizeof *x);
  chain(n, 1.01, eps, beta, x);
  hf_system *sys = make(n, x, kind);
  const double e = fd_error(sys, x, h, NULL);
  if (!(e <= tol)) fail_msg("%s: relative FD error %.3g > %.3g", what, e, tol);
  hf_system_destroy(&sys);
  free(x);
}

static void test_fd_generic(void **state) {
  (void)state;
  const double eps[5] = {0.004, -0.006, 0.002, 0.0, -0.003};
  const double beta[4] = {0.3, 1.1, 0.05, 2.0};
  check_fd(6, eps, beta, 1, 1e-7, 1e-6, "fene");
  check_fd(6, eps, beta, 2, 1e-6, 1e-7, "harmonic");
  check_fd(6, eps, beta, 4, 1e-6, 1e-7, "bending");
  check_fd(6, eps, beta, 1 | 4 | 8, 1e-7, 1e-6, "fene + bending + gravity");
}

/* Straight and nearly straight chains: the Hessian of beta^2 at beta = 0 */
static void test_fd_straight(void **state) {
  (void)state;
  const double eps[4] = {0, 0, 0, 0};
  const double b0[3] = {0, 0, 0}, btiny[3] = {1e-9, 3e-7, 2e-5}, bsmall[3] = {5e-3, 1.2e-2, 0.02};
  check_fd(5, eps, b0, 4, 1e-5, 1e-8, "straight, bending");
  check_fd(5, eps, btiny, 4, 1e-5, 1e-8, "beta ~ 1e-9..2e-5, bending");
  check_fd(5, eps, bsmall, 4, 1e-5, 1e-8, "beta ~ 5e-3..2e-2 (series/closed-form switch), bending");
  check_fd(5, eps, b0, 1 | 4, 1e-7, 1e-6, "straight, fene + bending");
  /* exact values at beta = 0 for three beads on the x axis, unit bonds:
   * U = C beta^2, C = A/(2 l0); a transverse displacement y of the middle bead
   * gives beta ~ 2y, U ~ 4 C y^2, so dF_y/dy of the middle bead is -8 C. */
  const double x[9] = {-1, 0, 0, 0, 0, 0, 1, 0, 0};
  hf_system *sys;
  hf_system_create(&sys);
  hf_system_add_fiber(sys, 3, x);
  hf_system_add_bending(sys, 2.0, 1.0); /* C = 1 */
  double J[81];
  assert_int_equal(hf_system_force_jacobian(sys, NULL, J), HF_OK);
  for (int i = 0; i < 81; i++) assert_true(isfinite(J[i]));
  assert_close(J[4 * 9 + 4], -8.0, 1e-14);   /* middle bead, y, y */
  assert_close(J[5 * 9 + 5], -8.0, 1e-14);   /* middle bead, z, z */
  assert_close(J[3 * 9 + 3], 0.0, 1e-14);    /* along the chain: no stiffness */
  assert_close(J[4 * 9 + 1], 4.0, 1e-14);    /* middle y vs first y */
  assert_close(J[1 * 9 + 7], -2.0, 1e-14);   /* end y vs other end y */
  hf_system_destroy(&sys);
}

static void test_fd_near_pi(void **state) {
  (void)state;
  const double eps[3] = {0, 0, 0};
  const double beta[2] = {3.0, 2.9}; /* folded: pi - 0.14, pi - 0.24 */
  check_fd(4, eps, beta, 4, 1e-6, 1e-6, "beta near pi, bending");
}

/* Bonds at 0.99 and -0.99 of the window: the FENE stiffness is ~ 1e4 k. */
static void test_fd_near_limit(void **state) {
  (void)state;
  const double eps[3] = {0.0099 / 1.01, -0.0099 / 1.01, 0.0095 / 1.01};
  const double beta[2] = {0.2, 0.1};
  check_fd(4, eps, beta, 1 | 4, 1e-9, 1e-5, "bonds at 0.99 of the limit");
}

static void test_symmetry_and_invariance(void **state) {
  (void)state;
  const size_t n = 7, n3 = 21;
  const double eps[6] = {0.003, -0.005, 0.008, -0.002, 0.0, 0.001};
  const double beta[5] = {0.4, 0.0, 1.3, 0.02, 0.7};
  double x[21], J[441], f[21], v[21], Jv[21], Jv2[21];
  chain(n, 1.01, eps, beta, x);
  hf_system *sys = make(n, x, 1 | 4 | 8);
  assert_int_equal(hf_system_force_jacobian(sys, NULL, J), HF_OK);
  assert_int_equal(hf_system_forces(sys, 0.0, NULL, f), HF_OK);
  double big = 0.0;
  for (size_t i = 0; i < n3 * n3; i++) big = fmax(big, fabs(J[i]));
  for (size_t i = 0; i < n3; i++)
    for (size_t j = 0; j < n3; j++) assert_close(J[i * n3 + j], J[j * n3 + i], 1e-13 * big);
  /* rigid translation in the null space; net force of every column zero */
  for (int a = 0; a < 3; a++)
    for (size_t i = 0; i < n3; i++) {
      double s = 0.0, c = 0.0;
      for (size_t q = 0; q < n; q++) {
        s += J[i * n3 + 3 * q + (size_t)a];
        c += J[(3 * q + (size_t)a) * n3 + i];
      }
      assert_close(s, 0.0, 1e-12 * big);
      assert_close(c, 0.0, 1e-12 * big);
    }
  /* rotation: U(R x) = U(x) gives J (w x x_i) = w x F_i (internal forces only) */
  hf_system *in = make(n, x, 1 | 4);
  double fi[21], Ji[441];
  hf_system_forces(in, 0.0, NULL, fi);
  hf_system_force_jacobian(in, NULL, Ji);
  const double w[3] = {0.3, -0.7, 0.5};
  for (size_t q = 0; q < n; q++) {
    v[3 * q] = w[1] * x[3 * q + 2] - w[2] * x[3 * q + 1];
    v[3 * q + 1] = w[2] * x[3 * q] - w[0] * x[3 * q + 2];
    v[3 * q + 2] = w[0] * x[3 * q + 1] - w[1] * x[3 * q];
  }
  assert_int_equal(hf_system_force_jvp(in, NULL, v, Jv), HF_OK);
  for (size_t q = 0; q < n; q++) {
    const double *F = fi + 3 * q;
    const double wf[3] = {w[1] * F[2] - w[2] * F[1], w[2] * F[0] - w[0] * F[2], w[0] * F[1] - w[1] * F[0]};
    for (int a = 0; a < 3; a++) assert_close(Jv[3 * q + a], wf[a], 1e-11 * big);
  }
  /* zero net torque to first order: sum v_i x F_i + x_i x (J v)_i = 0 for any v */
  uint64_t seed = 7;
  for (size_t i = 0; i < n3; i++) v[i] = t_rand(&seed) - 0.5;
  assert_int_equal(hf_system_force_jvp(in, NULL, v, Jv), HF_OK);
  double tq[3] = {0, 0, 0};
  for (size_t q = 0; q < n; q++) {
    const double *a = v + 3 * q, *F = fi + 3 * q, *r = x + 3 * q, *g = Jv + 3 * q;
    tq[0] += a[1] * F[2] - a[2] * F[1] + r[1] * g[2] - r[2] * g[1];
    tq[1] += a[2] * F[0] - a[0] * F[2] + r[2] * g[0] - r[0] * g[2];
    tq[2] += a[0] * F[1] - a[1] * F[0] + r[0] * g[1] - r[1] * g[0];
  }
  for (int a = 0; a < 3; a++) assert_close(tq[a], 0.0, 1e-11 * big);
  /* JVP against the dense product (also for the system with gravity) */
  assert_int_equal(hf_system_force_jvp(sys, NULL, v, Jv), HF_OK);
  for (size_t i = 0; i < n3; i++) {
    double s = 0.0;
    for (size_t j = 0; j < n3; j++) s += J[i * n3 + j] * v[j];
    Jv2[i] = s;
    assert_close(Jv[i], Jv2[i], 1e-12 * big);
  }
  (void)Ji;
  hf_system_destroy(&in);
  hf_system_destroy(&sys);
}

/* Several fibers: no coupling between fibers; gravity alone gives J = 0. */
static void test_multi_fiber(void **state) {
  (void)state;
  const double eps[3] = {0.002, -0.001, 0.003}, beta[2] = {0.3, 0.6};
  double x[24];
  chain(4, 1.01, eps, beta, x);
  for (int i = 0; i < 12; i++) x[12 + i] = x[i] + (i % 3 == 1 ? 3.0 : 0.5);
  hf_system *sys;
  hf_system_create(&sys);
  hf_system_add_fiber(sys, 4, x);
  hf_system_add_fiber(sys, 4, x + 12);
  const double g[3] = {0, 0, -0.25};
  hf_system_add_constant_force(sys, g);
  double J[576];
  assert_int_equal(hf_system_force_jacobian(sys, NULL, J), HF_OK);
  for (int i = 0; i < 576; i++) assert_true(J[i] == 0.0);
  hf_system_add_fene(sys, 14.544, 1.01, 0.01);
  hf_system_add_bending(sys, 0.91809, 1.01);
  const double e = fd_error(sys, x, 1e-7, J);
  if (!(e < 1e-6)) fail_msg("two fibers: FD error %g", e);
  for (int i = 0; i < 12; i++)
    for (int j = 12; j < 24; j++) {
      assert_true(J[i * 24 + j] == 0.0);
      assert_true(J[j * 24 + i] == 0.0);
    }
  hf_system_destroy(&sys);
}

static void test_errors(void **state) {
  (void)state;
  const double eps[2] = {0.0, 0.0}, beta[1] = {0.1};
  double x[9], J[81], v[9] = {0}, Jv[9];
  chain(3, 1.01, eps, beta, x);
  hf_system *sys = make(3, x, 1 | 4);
  assert_int_equal(hf_system_force_jacobian(NULL, x, J), HF_EINVAL);
  assert_int_equal(hf_system_force_jacobian(sys, x, NULL), HF_EINVAL);
  assert_int_equal(hf_system_force_jvp(sys, x, NULL, Jv), HF_EINVAL);
  assert_int_equal(hf_system_force_jvp(sys, x, v, v), HF_EINVAL);
  v[0] = NAN;
  assert_int_equal(hf_system_force_jvp(sys, x, v, Jv), HF_EINVAL);
  v[0] = 0.0;
  x[3] += 0.02; /* bond 0-1 stretched beyond the window */
  assert_int_equal(hf_system_force_jacobian(sys, x, J), HF_EDOMAIN);
  assert_int_equal(hf_system_force_jvp(sys, x, v, Jv), HF_EDOMAIN);
  const char *msg;
  assert_int_equal(hf_system_last_error(sys, &msg), HF_EDOMAIN);
  assert_non_null(strstr(msg, "window"));
  x[3] = NAN;
  assert_int_equal(hf_system_force_jacobian(sys, x, J), HF_EDOMAIN);
  hf_system_destroy(&sys);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_fd_generic),     cmocka_unit_test(test_fd_straight),
      cmocka_unit_test(test_fd_near_pi),     cmocka_unit_test(test_fd_near_limit),
      cmocka_unit_test(test_symmetry_and_invariance), cmocka_unit_test(test_multi_fiber),
      cmocka_unit_test(test_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
