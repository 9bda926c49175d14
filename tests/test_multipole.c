/* The public multipole evaluator: Stokes limits, the exact two-sphere functions
 * with lubrication, the RPY limit at L = 1, the C1/C5 tables, touching doublets,
 * symmetry, positive definiteness, invariance, continuity at the cut-off, errors. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber.h"
#include "internal/jeffrey_onishi.h"
#include "test_util.h"

static hf_mobility *make(int L, int lub, double a, double eta) {
  hf_mobility *m;
  assert_int_equal(hf_mobility_create(&m, "multipole", a, eta), HF_OK);
  assert_int_equal(hf_mobility_set_order(m, L), HF_OK);
  assert_int_equal(hf_mobility_set_lubrication(m, lub), HF_OK);
  return m;
}

/* The ten KK mobility scalars of two spheres at distance s along z (a = 1, eta = 1). */
static void pair_scalars(hf_mobility *m, double s, double out[10]) {
  const double x[6] = {0, 0, 0, 0, 0, s};
  double G[144];
  assert_int_equal(hf_mobility_grand_matrix(m, 2, x, G), HF_OK);
#define E(r, c) G[(r) * 12 + (c)]
  const double t = 6 * T_PI, b = 4 * T_PI, c = 8 * T_PI;
  out[0] = t * E(2, 2);  /* x11a */
  out[1] = t * E(2, 8);  /* x12a */
  out[2] = t * E(0, 0);  /* y11a */
  out[3] = t * E(0, 6);  /* y12a */
  out[4] = b * E(3, 1);  /* y11b = (Omega_1)_x / (F_1)_y */
  out[5] = b * E(3, 7);  /* y12b = (Omega_1)_x / (F_2)_y */
  out[6] = c * E(5, 5);  /* x11c */
  out[7] = c * E(5, 11); /* x12c */
  out[8] = c * E(3, 3);  /* y11c */
  out[9] = c * E(3, 9);  /* y12c */
#undef E
}

static void test_one_sphere_every_order(void **state) {
  (void)state;
  const double a = 0.7, eta = 1.3, x[3] = {1, -2, 3};
  for (int L = 1; L <= 12; L++)
    for (int lub = 0; lub <= 1; lub++) {
      hf_mobility *m = make(L, lub, a, eta);
      double G[36];
      assert_int_equal(hf_mobility_grand_matrix(m, 1, x, G), HF_OK);
      for (int r = 0; r < 6; r++)
        for (int c = 0; c < 6; c++) {
          double expect = 0.0;
          if (r == c) expect = r < 3 ? 1 / (6 * T_PI * eta * a) : 1 / (8 * T_PI * eta * a * a * a);
          assert_close(G[6 * r + c], expect, 1e-14 * fabs(expect) + 1e-17);
        }
      hf_mobility_destroy(&m);
    }
}

static void test_two_spheres_exact_with_lubrication(void **state) {
  (void)state;
  const double ss[] = {2.000001, 2.0002, 2.001, 2.01, 2.05, 2.1, 2.5, 3.0, 4.0, 6.0, 8.0, 12.0, 20.0};
  for (int L = 1; L <= 4; L++) {
    hf_mobility *m = make(L, 1, 1.0, 1.0);
    const double cut = hf_mobility_lubrication_cutoff(m);
    assert_true(cut > 3.0);
    for (size_t k = 0; k < sizeof ss / sizeof ss[0]; k++) {
      double got[10], ex[10];
      pair_scalars(m, ss[k], got);
      assert_int_equal(hf__jo_mobility(ss[k], ex), HF_OK);
      /* inside the corrected range: the exact functions; beyond: within the tolerance */
      const double tol = ss[k] < cut - 0.5 ? 1e-8 : 2e-6;
      for (int f = 0; f < 10; f++)
        if (!(fabs(got[f] - ex[f]) <= tol))
          fail_msg("L = %d, s = %g, function %d: %.12g vs exact %.12g", L, ss[k], f, got[f], ex[f]);
    }
    hf_mobility_destroy(&m);
  }
}

/* reference values C1 (docs/reference-values.md), [MP] rows without lubrication (a few rows through the public API) */
static void test_c1_rows_without_lubrication(void **state) {
  (void)state;
  struct row { int L; double s, v[10]; } rows[] = {
      {1, 2.01, {0.9969671, 0.6231251, 0.9992418, 0.4347061, 0.0000000, -0.1237593, 1.0000000, 0.1231436, 1.0000000, -0.0615718}},
      {3, 2.01, {0.8668058, 0.6822189, 0.9671347, 0.4438093, 0.0281847, -0.1296146, 0.9822893, 0.1270434, 0.8921210, -0.0595291}},
      {3, 2.5, {0.9292313, 0.5571726, 0.9940034, 0.3324366, 0.0045492, -0.0801786, 0.9973947, 0.0641611, 0.9773374, -0.0295839}},
      {8, 3.0, {0.9612799, 0.4707601, 0.9982367, 0.2685653, 0.0010625, -0.0555843, 0.9994183, 0.0370512, 0.9928936, -0.0178387}},
  };
  for (size_t r = 0; r < sizeof rows / sizeof rows[0]; r++) {
    hf_mobility *m = make(rows[r].L, 0, 1.0, 1.0);
    double got[10];
    pair_scalars(m, rows[r].s, got);
    for (int f = 0; f < 10; f++) assert_close(got[f], rows[r].v[f], 1.5e-7);
    hf_mobility_destroy(&m);
  }
  /* convergence in L toward the exact values at s = 2.1 (x11a monotone from above) */
  double prev = INFINITY, ex[10];
  hf__jo_mobility(2.1, ex);
  for (int L = 1; L <= 8; L++) {
    hf_mobility *m = make(L, 0, 1.0, 1.0);
    double got[10];
    pair_scalars(m, 2.1, got);
    assert_true(got[0] < prev && got[0] > ex[0]);
    prev = got[0];
    hf_mobility_destroy(&m);
  }
}

static void test_l1_mutual_equals_rpy(void **state) {
  (void)state;
  hf_mobility *m = make(1, 0, 1.0, 1.0), *rp;
  hf_mobility_create(&rp, "rp", 1.0, 1.0);
  uint64_t seed = 3;
  for (int k = 0; k < 10; k++) {
    const double s = 2.1 + 6 * t_rand(&seed);
    const double th = T_PI * t_rand(&seed), ph = 2 * T_PI * t_rand(&seed);
    const double x[6] = {0.3, 0.1, -0.2, 0.3 + s * sin(th) * cos(ph), 0.1 + s * sin(th) * sin(ph), -0.2 + s * cos(th)};
    double A[36], B[36];
    hf_mobility_matrix(m, 2, x, A);
    hf_mobility_matrix(rp, 2, x, B);
    for (int r = 0; r < 3; r++)
      for (int c = 3; c < 6; c++) assert_close(6 * T_PI * A[6 * r + c], 6 * T_PI * B[6 * r + c], 5e-7);
  }
  hf_mobility_destroy(&m);
  hf_mobility_destroy(&rp);
}

/* Torque-free sedimentation of a pair relative to one sphere (reference values C4, docs/reference-values.md). */
static void test_touching_doublets(void **state) {
  (void)state;
  const double s[3] = {2.02, 2.002, 2.0002};
  const double along[3] = {1.547265, 1.549769, 1.550020}, across[3] = {1.403225, 1.401374, 1.397950};
  hf_mobility *m = make(3, 1, 1.0, 1.0);
  for (int k = 0; k < 3; k++) {
    const double x[6] = {0, 0, 0, 0, 0, s[k]};
    const double fz[6] = {0, 0, 1, 0, 0, 1}, fx[6] = {1, 0, 0, 1, 0, 0};
    double u[6];
    assert_int_equal(hf_mobility_apply(m, 2, x, fz, u), HF_OK);
    assert_close(6 * T_PI * u[2], along[k], 2e-6);
    assert_close(u[5], u[2], 1e-14);
    assert_int_equal(hf_mobility_apply(m, 2, x, fx, u), HF_OK);
    assert_close(6 * T_PI * u[0], across[k], 2e-6);
  }
  hf_mobility_destroy(&m);
}

/* reference values C5 (docs/reference-values.md) at L = 3 with lubrication: 3 spheres at gap 0.1 a. */
static void test_three_spheres_c5(void **state) {
  (void)state;
  hf_mobility *m = make(3, 1, 1.0, 1.0);
  const double chain[9] = {-2.1, 0, 0, 0, 0, 0, 2.1, 0, 0};
  const double tri[9] = {0, 0, 0, 2.1, 0, 0, 1.05, 2.1 * sqrt(3.0) / 2, 0};
  double u[9];
  const double fx[9] = {1, 0, 0, 1, 0, 0, 1, 0, 0}, fz[9] = {0, 0, 1, 0, 0, 1, 0, 0, 1};
  const double k = 6 * T_PI;
  hf_mobility_apply(m, 3, chain, fx, u);
  assert_close(k * u[0], 1.909252, 3e-5);
  assert_close(k * u[3], 1.955887, 3e-5);
  hf_mobility_apply(m, 3, chain, fz, u);
  assert_close(k * u[2], 1.578103, 3e-5);
  assert_close(k * u[5], 1.782462, 3e-5);
  hf_mobility_apply(m, 3, tri, fx, u);
  assert_close(k * u[0], 1.918195, 3e-5);
  assert_close(k * u[3], 1.918195, 3e-5);
  hf_mobility_apply(m, 3, tri, fz, u);
  assert_close(k * u[2], 1.778864, 3e-5);
  hf_mobility_destroy(&m);
}

/* Random non-overlapping configuration of n spheres (radius a), some close. */
static void random_config(uint64_t *seed, size_t n, double a, double *x) {
  for (size_t i = 0; i < n; i++) {
    for (;;) {
      for (int k = 0; k < 3; k++) x[3 * i + k] = a * 6 * t_rand(seed);
      int ok = 1;
      for (size_t j = 0; j < i && ok; j++) {
        double d2 = 0;
        for (int k = 0; k < 3; k++) d2 += (x[3 * i + k] - x[3 * j + k]) * (x[3 * i + k] - x[3 * j + k]);
        ok = d2 > (2.02 * a) * (2.02 * a);
      }
      if (ok) break;
    }
  }
}

static void test_symmetry_definiteness_invariance(void **state) {
  (void)state;
  uint64_t seed = 99;
  const double a = 0.5, eta = 0.4;
  for (int L = 2; L <= 3; L++) {
    hf_mobility *m = make(L, 1, a, eta);
    for (int trial = 0; trial < 3; trial++) {
      const size_t n = 5, N = 6 * n;
      double x[15], y[15], G[900], H[900], R[9];
      random_config(&seed, n, a, x);
      assert_int_equal(hf_mobility_grand_matrix(m, n, x, G), HF_OK);
      for (size_t r = 0; r < N; r++)
        for (size_t c = 0; c < N; c++) assert_close(G[r * N + c], G[c * N + r], 1e-12 * fabs(G[r * N + r]));
      /* rotate about a random axis and translate; vectors and pseudovectors both rotate with R */
      double ax[3] = {t_rand(&seed) - .5, t_rand(&seed) - .5, t_rand(&seed) - .5}, nn = 0, ang = 2.0;
      for (int k = 0; k < 3; k++) nn += ax[k] * ax[k];
      for (int k = 0; k < 3; k++) ax[k] /= sqrt(nn);
      const double c = cos(ang), s = sin(ang);
      const double K[9] = {0, -ax[2], ax[1], ax[2], 0, -ax[0], -ax[1], ax[0], 0};
      for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) {
          double kk = 0;
          for (int l = 0; l < 3; l++) kk += K[3 * i + l] * K[3 * l + j];
          R[3 * i + j] = (i == j) + s * K[3 * i + j] + (1 - c) * kk;
        }
      for (size_t i = 0; i < n; i++)
        for (int r = 0; r < 3; r++) {
          y[3 * i + r] = 7.0;
          for (int k = 0; k < 3; k++) y[3 * i + r] += R[3 * r + k] * x[3 * i + k];
        }
      assert_int_equal(hf_mobility_grand_matrix(m, n, y, H), HF_OK);
      /* H = Rbig G Rbig^T */
      for (size_t bi = 0; bi < 2 * n; bi++)
        for (size_t bj = 0; bj < 2 * n; bj++)
          for (int r = 0; r < 3; r++)
            for (int q = 0; q < 3; q++) {
              double v = 0;
              for (int k = 0; k < 3; k++)
                for (int l = 0; l < 3; l++) v += R[3 * r + k] * G[(3 * bi + k) * N + 3 * bj + l] * R[3 * q + l];
              assert_close(H[(3 * bi + r) * N + 3 * bj + q], v, 1e-11 * fabs(G[0]));
            }
      /* apply = translational block times f */
      double f[15], u[15], Mt[225];
      for (int k = 0; k < 15; k++) f[k] = t_rand(&seed) - 0.5;
      assert_int_equal(hf_mobility_apply(m, n, x, f, u), HF_OK);
      assert_int_equal(hf_mobility_matrix(m, n, x, Mt), HF_OK);
      for (size_t i = 0; i < 15; i++) {
        double v = 0;
        for (size_t j = 0; j < 15; j++) v += Mt[i * 15 + j] * f[j];
        assert_close(u[i], v, 1e-12 * fabs(G[0]) * 10);
      }
      if (!t_cholesky(G, N)) fail_msg("L = %d: grand mobility not positive definite", L);
    }
    hf_mobility_destroy(&m);
  }
}

static void test_continuity_at_cutoff(void **state) {
  (void)state;
  hf_mobility *m = make(3, 1, 1.0, 1.0);
  const double cut = hf_mobility_lubrication_cutoff(m);
  const double probes[2] = {cut, cut - 0.5}; /* end and start of the taper */
  for (int k = 0; k < 2; k++) {
    double lo[10], hi[10];
    pair_scalars(m, probes[k] - 1e-9, lo);
    pair_scalars(m, probes[k] + 1e-9, hi);
    /* the functions move by their slope (~0.03/a at s ~ 8) over 2e-9: a jump of the
     * untapered correction (up to the 1e-6 tolerance) would show far above this */
    for (int f = 0; f < 10; f++) assert_close(lo[f], hi[f], 2e-10);
  }
  /* a third sphere far away changes nothing about continuity: apply across the cut-off */
  double prev[6] = {0};
  for (int i = -5; i <= 5; i++) {
    const double s = cut + 1e-4 * i, x[6] = {0, 0, 0, s, 0, 0}, f[6] = {0.3, 0, 1, 0, 0.2, 1};
    double u[6];
    assert_int_equal(hf_mobility_apply(m, 2, x, f, u), HF_OK);
    if (i > -5)
      for (int k = 0; k < 6; k++) assert_close(u[k], prev[k], 1e-6); /* smooth: step 1e-4 moves u by <1e-6 */
    memcpy(prev, u, sizeof u);
  }
  hf_mobility_destroy(&m);
}

/* Invert an SPD matrix in place (Gauss-Jordan without pivoting is fine for SPD). */
static void spd_inverse(double *A, int n) {
  for (int k = 0; k < n; k++) {
    const double p = A[k * n + k];
    A[k * n + k] = 1.0;
    for (int j = 0; j < n; j++) A[k * n + j] /= p;
    for (int i = 0; i < n; i++)
      if (i != k) {
        const double f = A[i * n + k];
        A[i * n + k] = 0.0;
        for (int j = 0; j < n; j++) A[i * n + j] -= f * A[k * n + j];
      }
  }
}

/* reference values C6 (docs/reference-values.md): HYDROLIB's example, a rigid chain of 6 touching spheres at
 * L = 3 with lubrication, rigid-body friction about the centre, eta = 1/(4 pi), a = 1.
 * HYDROLIB corrects nearest neighbours only (r_c = 3a); we correct every pair
 * within our tolerance-chosen cut-off (8.05 a at L = 3), so agreement is expected to
 * the size of the correction beyond 3a (~1e-4 relative), not to round-off. */
static void test_rigid_chain_hydrolib(void **state) {
  (void)state;
  hf_mobility *m = make(3, 1, 1.0, 1.0 / (4 * T_PI));
  const int n = 6, N = 36;
  double x[18] = {0}, G[36 * 36];
  for (int i = 0; i < n; i++) x[3 * i] = i * (2.0 + 1e-6);
  assert_int_equal(hf_mobility_grand_matrix(m, (size_t)n, x, G), HF_OK);
  spd_inverse(G, N); /* grand friction */
  const double c = 2.5 * (2.0 + 1e-6);
  /* K: rigid (V, W) -> bead (U_i, Omega_i), U_i = V + W x (r_i - c) */
  double K[36 * 6] = {0};
  for (int i = 0; i < n; i++) {
    const double r[3] = {x[3 * i] - c, 0, 0};
    for (int a = 0; a < 3; a++) {
      K[(6 * i + a) * 6 + a] = 1.0;
      K[(6 * i + 3 + a) * 6 + 3 + a] = 1.0;
    }
    /* W x r: column 3+b of row a is eps_{a b k} r_k */
    K[(6 * i + 1) * 6 + 5] = r[0];  /* (W x r)_y = W_z r_x */
    K[(6 * i + 2) * 6 + 4] = -r[0]; /* (W x r)_z = -W_y r_x */
  }
  double R[36] = {0};
  for (int p = 0; p < 6; p++)
    for (int q = 0; q < 6; q++)
      for (int i = 0; i < N; i++)
        for (int j = 0; j < N; j++) R[p * 6 + q] += K[i * 6 + p] * G[i * N + j] * K[j * 6 + q];
  const double hydrolib[4] = {3.288792419691321, 4.296910545080898, 9.912899454371797, 94.71505251108327};
  const double ours[4] = {R[0], R[7], R[21], R[28]};
  if (getenv("HF_TEST_VERBOSE")) printf("rigid chain: %.9g %.9g %.9g %.9g\n", ours[0], ours[1], ours[2], ours[3]);
  for (int k = 0; k < 4; k++)
    if (!(fabs(ours[k] - hydrolib[k]) <= 3e-4 * hydrolib[k]))
      fail_msg("rigid chain entry %d: %.9g vs HYDROLIB %.9g", k, ours[k], hydrolib[k]);
  hf_mobility_destroy(&m);
}

static void test_errors(void **state) {
  (void)state;
  hf_mobility *m = make(3, 1, 0.5, 1.0), *rp;
  const char *msg;
  const double touch[6] = {0, 0, 0, 1.0, 0, 0}, over[6] = {0, 0, 0, 0.7, 0, 0}, f[6] = {0, 0, 1, 0, 0, 1};
  double u[6], M[36];
  assert_int_equal(hf_mobility_apply(m, 2, over, f, u), HF_EDOMAIN);
  hf_mobility_last_error(m, &msg);
  assert_non_null(strstr(msg, "beads 0 and 1 overlap"));
  assert_int_equal(hf_mobility_matrix(m, 2, touch, M), HF_EDOMAIN);
  assert_int_equal(hf_mobility_set_order(m, 0), HF_EINVAL);
  assert_int_equal(hf_mobility_set_order(m, HF_MULTIPOLE_MAX_ORDER + 1), HF_EINVAL);
  assert_int_equal(hf_mobility_order(m), 3); /* unchanged after a refused change */
  assert_int_equal(hf_mobility_set_lubrication(m, 2), HF_EINVAL);
  assert_int_equal(hf_mobility_set_lubrication_tolerance(m, 0.0), HF_EINVAL);
  assert_int_equal(hf_mobility_set_lubrication_tolerance(m, 1e-4), HF_OK);
  assert_true(hf_mobility_lubrication_cutoff(m) < 8.0);
  hf_mobility_create(&rp, "rp", 0.5, 1.0);
  assert_int_equal(hf_mobility_set_order(rp, 3), HF_ENOTSUP);
  assert_int_equal(hf_mobility_set_lubrication(rp, 1), HF_ENOTSUP);
  assert_int_equal(hf_mobility_grand_matrix(rp, 2, over, M), HF_ENOTSUP);
  assert_int_equal(hf_mobility_order(rp), 0);
  assert_true(hf_mobility_lubrication_cutoff(rp) == 0.0);
  hf_mobility_destroy(&rp);
  hf_mobility_set_lubrication(m, 0);
  assert_true(hf_mobility_lubrication_cutoff(m) == 0.0);
  hf_mobility_destroy(&m);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_one_sphere_every_order),
      cmocka_unit_test(test_two_spheres_exact_with_lubrication),
      cmocka_unit_test(test_c1_rows_without_lubrication),
      cmocka_unit_test(test_l1_mutual_equals_rpy),
      cmocka_unit_test(test_touching_doublets),
      cmocka_unit_test(test_three_spheres_c5),
      cmocka_unit_test(test_symmetry_definiteness_invariance),
      cmocka_unit_test(test_continuity_at_cutoff),
      cmocka_unit_test(test_rigid_chain_hydrolib),
      cmocka_unit_test(test_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
