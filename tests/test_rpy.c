/* Rotne–Prager–Yamakawa and free-draining mobilities: analytic values,
 * symmetry, positive definiteness (overlaps included), continuity at r = 2a. */
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "test_util.h"

static void pair_matrix(hf_mobility *m, double r, const double *dir, double *M) {
  const double x[6] = {0, 0, 0, r * dir[0], r * dir[1], r * dir[2]};
  assert_int_equal(hf_mobility_matrix(m, 2, x, M), HF_OK);
}

static void test_rpy_far_and_overlap_values(void **state) {
  (void)state;
  const double a = 0.7, eta = 1.3, mu0 = 1.0 / (6 * T_PI * eta * a);
  hf_mobility *m;
  assert_int_equal(hf_mobility_create(&m, "rp", a, eta), HF_OK);
  assert_string_equal(hf_mobility_name(m), "rp");
  const double ez[3] = {0, 0, 1};
  double M[36];
  /* far: x12a = 3a/(2r) - a^3/r^3 (along), y12a = 3a/(4r) + a^3/(2r^3) (across), in mu0 */
  for (double r = 2 * a; r < 20; r *= 1.7) {
    pair_matrix(m, r, ez, M);
    const double q = a / r;
    assert_close(M[2 * 6 + 5], mu0 * (1.5 * q - q * q * q), 1e-15);
    assert_close(M[0 * 6 + 3], mu0 * (0.75 * q + 0.5 * q * q * q), 1e-15);
    assert_close(M[0 * 6 + 5], 0.0, 1e-16);
    assert_close(M[0], mu0, 1e-16);
  }
  /* overlap: mu0 [(1 - 9r/32a) I + (3r/32a) rr] */
  for (double r = 0.1 * a; r < 2 * a; r += 0.3 * a) {
    pair_matrix(m, r, ez, M);
    assert_close(M[2 * 6 + 5], mu0 * (1 - 9 * r / (32 * a) + 3 * r / (32 * a)), 1e-15);
    assert_close(M[0 * 6 + 3], mu0 * (1 - 9 * r / (32 * a)), 1e-15);
  }
  /* coincident beads: the overlap form gives mu0 I, no NaN */
  pair_matrix(m, 0.0, ez, M);
  assert_close(M[0 * 6 + 3], mu0, 1e-16);
  hf_mobility_destroy(&m);
  assert_null(m);
}

static void test_rpy_continuous_at_contact(void **state) {
  (void)state;
  hf_mobility *m;
  hf_mobility_create(&m, "rpy", 0.5, 1.0);
  const double dir[3] = {0.6, 0.0, 0.8};
  double Mi[36], Mo[36];
  pair_matrix(m, 1.0 - 1e-12, dir, Mi);
  pair_matrix(m, 1.0 + 1e-12, dir, Mo);
  for (int i = 0; i < 36; i++) assert_close(Mi[i], Mo[i], 1e-12);
  hf_mobility_destroy(&m);
}

static void test_rpy_symmetric_positive_definite(void **state) {
  (void)state;
  uint64_t seed = 12345;
  hf_mobility *m;
  hf_mobility_create(&m, "rp", 0.5, 0.3);
  for (int trial = 0; trial < 20; trial++) {
    const size_t n = 2 + (size_t)(t_rand(&seed) * 12);
    const double box = 0.5 + 3.0 * t_rand(&seed); /* small boxes: many overlaps */
    double *x = malloc(3 * n * sizeof *x), *M = malloc(9 * n * n * sizeof *M);
    for (size_t i = 0; i < 3 * n; i++) x[i] = box * t_rand(&seed);
    assert_int_equal(hf_mobility_matrix(m, n, x, M), HF_OK);
    const size_t N = 3 * n;
    for (size_t i = 0; i < N; i++)
      for (size_t j = 0; j < N; j++) assert_true(M[i * N + j] == M[j * N + i]);
    /* apply agrees with the matrix */
    double *f = malloc(N * sizeof *f), *u = malloc(N * sizeof *u);
    for (size_t i = 0; i < N; i++) f[i] = t_rand(&seed) - 0.5;
    assert_int_equal(hf_mobility_apply(m, n, x, f, u), HF_OK);
    for (size_t i = 0; i < N; i++) {
      double s = 0;
      for (size_t j = 0; j < N; j++) s += M[i * N + j] * f[j];
      assert_close(u[i], s, 1e-14);
    }
    if (!t_cholesky(M, N)) fail_msg("RPY matrix not positive definite (n = %zu, box %g)", n, box);
    free(x);
    free(M);
    free(f);
    free(u);
  }
  hf_mobility_destroy(&m);
}

/* The vectorised apply equals the matrix for every loop remainder, with
 * coincident beads, beads exactly at contact and overlapping beads. */
static void test_rpy_apply_equals_matrix(void **state) {
  (void)state;
  uint64_t seed = 99;
  hf_mobility *m;
  assert_int_equal(hf_mobility_create(&m, "rp", 0.8, 1.7), HF_OK);
  for (size_t n = 1; n <= 70; n += (n < 12 ? 1 : 7)) {
    const size_t N = 3 * n;
    double *x = malloc(N * sizeof *x), *M = malloc(N * N * sizeof *M), *f = malloc(N * sizeof *f),
           *u = malloc(N * sizeof *u);
    for (size_t i = 0; i < N; i++) {
      x[i] = 4.0 * cbrt((double)n) * t_rand(&seed);
      f[i] = t_rand(&seed) - 0.5;
    }
    if (n >= 3) {
      for (int k = 0; k < 3; k++) x[3 + k] = x[k]; /* beads 0 and 1 coincide */
      x[6] = x[0] + 1.6, x[7] = x[1], x[8] = x[2]; /* bead 2 touches bead 0 (r = 2a) */
    }
    assert_int_equal(hf_mobility_matrix(m, n, x, M), HF_OK);
    assert_int_equal(hf_mobility_apply(m, n, x, f, u), HF_OK);
    double worst = 0.0, scale = 0.0;
    for (size_t i = 0; i < N; i++) {
      double s = 0.0;
      for (size_t j = 0; j < N; j++) s += M[i * N + j] * f[j];
      worst = fmax(worst, fabs(u[i] - s));
      scale = fmax(scale, fabs(s));
    }
    assert_true(worst <= 1e-14 * scale);
    free(x);
    free(M);
    free(f);
    free(u);
  }
  hf_mobility_destroy(&m);
}

static void test_free_draining(void **state) {
  (void)state;
  hf_mobility *m;
  assert_int_equal(hf_mobility_create(&m, "free", 2.0, 3.0), HF_OK);
  const double x[6] = {0, 0, 0, 1, 0, 0}, f[6] = {1, 2, 3, 4, 5, 6};
  double u[6], M[36];
  assert_int_equal(hf_mobility_apply(m, 2, x, f, u), HF_OK);
  for (int i = 0; i < 6; i++) assert_close(u[i], f[i] / (36 * T_PI), 1e-16);
  assert_int_equal(hf_mobility_matrix(m, 2, x, M), HF_OK);
  assert_true(M[1] == 0.0 && M[3] == 0.0);
  assert_int_equal(hf_mobility_num_evaluations(m), 2);
  hf_mobility_destroy(&m);
}

static void test_mobility_errors(void **state) {
  (void)state;
  hf_mobility *m = (hf_mobility *)&m;
  assert_int_equal(hf_mobility_create(&m, "nope", 1, 1), HF_EINVAL);
  assert_null(m);
  assert_int_equal(hf_mobility_create(&m, "rp", -1, 1), HF_EINVAL);
  assert_int_equal(hf_mobility_create(&m, "rp", 1, NAN), HF_EINVAL);
  assert_int_equal(hf_mobility_create(&m, NULL, 1, 1), HF_EINVAL);
  assert_int_equal(hf_mobility_create(NULL, "rp", 1, 1), HF_EINVAL);
  assert_int_equal(hf_mobility_create(&m, "rp", 1, 1), HF_OK);
  const double x[6] = {0, 0, 0, 1, NAN, 0}, xg[6] = {0, 0, 0, 3, 0, 0}, f[6] = {0};
  double u[6];
  const char *msg;
  assert_int_equal(hf_mobility_apply(m, 2, x, f, u), HF_EINVAL);
  assert_int_equal(hf_mobility_last_error(m, &msg), HF_EINVAL);
  assert_non_null(strstr(msg, "finite"));
  assert_int_equal(hf_mobility_apply(m, 2, xg, NULL, u), HF_EINVAL);
  assert_int_equal(hf_mobility_apply(m, 2, xg, f, (double *)f), HF_EINVAL);
  assert_int_equal(hf_mobility_apply(m, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf_mobility_matrix(m, 2, xg, NULL), HF_EINVAL);
  assert_int_equal(hf_mobility_matrix(m, (size_t)1 << 40, xg, u), HF_EINVAL);
  assert_int_equal(hf_mobility_apply(NULL, 2, xg, f, u), HF_EINVAL);
  assert_int_equal(hf_mobility_last_error(NULL, &msg), HF_EINVAL);
  hf_mobility_destroy(&m);
  hf_mobility_destroy(&m); /* NULL is fine */
  hf_mobility_destroy(NULL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_rpy_far_and_overlap_values), cmocka_unit_test(test_rpy_continuous_at_contact),
      cmocka_unit_test(test_rpy_symmetric_positive_definite), cmocka_unit_test(test_free_draining),
      cmocka_unit_test(test_rpy_apply_equals_matrix), cmocka_unit_test(test_mobility_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
