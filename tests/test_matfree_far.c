/* Tests of the matrix-free engine's far field through the FMM
 * (lib/multipole/galerkin_matfree.c with galerkin_far.c and laplace.c):
 * the Galerkin product against every pair exactly (the engine's exact path,
 * itself tested against the dense pair blocks in test_matfree.c), its error
 * against the far-field tolerance, velocities with lubrication and the grand
 * apply against the dense path, invariance under a shift of the cloud, the
 * auto choice and the error paths. */
#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

#include "test_util.h"
#include "fiber_cloud.h"
#include "matfree_ref.h"
#include "internal/galerkin.h"
#include "internal/jeffrey_onishi.h"
#include "internal/matfree.h"

static double rel2(size_t len, const double *a, const double *ref) {
  double e = 0.0, r = 0.0;
  for (size_t i = 0; i < len; ++i) {
    e += (a[i] - ref[i]) * (a[i] - ref[i]);
    r += ref[i] * ref[i];
  }
  return sqrt(e / r);
}

static hf__mf *make(int L, int mode, double tol) {
  hf__mf *mf = NULL;
  assert_int_equal(hf__mf_create(&mf, L), HF_OK);
  assert_int_equal(hf__mf_set_far(mf, mode, tol), HF_OK);
  return mf;
}

/* The product through the FMM against every pair exactly: error below the
 * tolerance (relative, 2-norm), falling with it; with a huge cloud spacing
 * nothing is near and the far field carries everything. */
static void test_product_vs_exact(void **state) {
  (void)state;
  const int Ls[] = {1, 3};
  for (int a = 0; a < 2; ++a) {
    const int L = Ls[a];
    const size_t nf = L == 3 ? 80 : 150, n = 4 * nf, len = n * hf__mp_nunk(L);
    double *x = malloc(3 * n * sizeof *x), *c = malloc(len * sizeof *c), *t = malloc(len * sizeof *t),
           *ref = malloc(len * sizeof *ref);
    assert_int_equal(fiber_cloud(nf, 0.2, 5 + (uint64_t)L, x), 0);
    uint64_t s = 3;
    for (size_t i = 0; i < len; ++i) c[i] = 2.0 * t_rand(&s) - 1.0;
    hf__mf *ex = make(L, HF__MF_FAR_EXACT, 0.0);
    assert_int_equal(hf__mf_prepare(ex, n, x, 0, NULL, NULL, NULL), HF_OK);
    assert_int_equal(hf__mf_far_used(ex), 0);
    assert_int_equal(hf__mf_galerkin_apply(ex, c, ref), HF_OK);
    double prev = 1.0;
    const double tols[] = {1e-3, 1e-5, 1e-7, 1e-9};
    for (int q = 0; q < 4; ++q) {
      hf__mf *mf = make(L, HF__MF_FAR_FMM, tols[q]);
      assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
      assert_int_equal(hf__mf_far_used(mf), 1);
      assert_true(hf__mf_near_pairs(mf) < n * (n - 1) / 2); /* something is far */
      assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
      const double err = rel2(len, t, ref);
      print_message("L = %d, far tolerance %.0e (p %d): product error %.3g\n", L, tols[q], hf__mf_far_order(mf), err);
      assert_true(err <= tols[q]);
      assert_true(err < prev || err < 1e-13);
      prev = err;
      /* the same product twice: the same bits */
      double *t2 = malloc(len * sizeof *t2);
      assert_int_equal(hf__mf_galerkin_apply(mf, c, t2), HF_OK);
      assert_memory_equal(t, t2, len * sizeof *t);
      free(t2);
      hf__mf_destroy(mf);
    }
    hf__mf_destroy(ex);
    free(x);
    free(c);
    free(t);
    free(ref);
  }
}

/* Other shapes than a cloud: a straight chain of 320 beads (a long fiber:
 * binary tree along a line), a plane of beads and two clusters 500 radii
 * apart; the product within the tolerance. */
static void test_product_other_shapes(void **state) {
  (void)state;
  const int L = 3;
  const size_t n = 320, len = n * hf__mp_nunk(L);
  double *x = malloc(3 * n * sizeof *x), *c = malloc(len * sizeof *c), *t = malloc(len * sizeof *t),
         *ref = malloc(len * sizeof *ref);
  uint64_t s = 23;
  for (size_t i = 0; i < len; ++i) c[i] = 2.0 * t_rand(&s) - 1.0;
  for (int shape = 0; shape < 3; ++shape) {
    for (size_t i = 0; i < n; ++i) {
      double *p = x + 3 * i;
      if (shape == 0) { /* chain, bond 2.02 */
        p[0] = 2.02 * (double)i, p[1] = 0.05 * sin((double)i), p[2] = 0.0;
      } else if (shape == 1) { /* 16 x 20 plane, spacing 2.5 */
        p[0] = 2.5 * (double)(i % 16), p[1] = 2.5 * (double)(i / 16), p[2] = 0.0;
      } else { /* two 4 x 4 x 10 blocks, spacing 3, 500 apart */
        const size_t k = i % 160;
        p[0] = 3.0 * (double)(k % 4) + (i < 160 ? 0.0 : 500.0), p[1] = 3.0 * (double)((k / 4) % 4),
        p[2] = 3.0 * (double)(k / 16);
      }
    }
    hf__mf *ex = make(L, HF__MF_FAR_EXACT, 0.0), *mf = make(L, HF__MF_FAR_FMM, 1e-6);
    assert_int_equal(hf__mf_prepare(ex, n, x, 0, NULL, NULL, NULL), HF_OK);
    assert_int_equal(hf__mf_galerkin_apply(ex, c, ref), HF_OK);
    assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
    assert_true(hf__mf_near_pairs(mf) < n * (n - 1) / 2);
    assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
    const double err = rel2(len, t, ref);
    print_message("shape %d (p %d, %zu near pairs): product error %.3g\n", shape, hf__mf_far_order(mf),
                  hf__mf_near_pairs(mf), err);
    assert_true(err <= 1e-6);
    hf__mf_destroy(ex);
    hf__mf_destroy(mf);
  }
  free(x);
  free(c);
  free(t);
  free(ref);
}

/* A cloud shifted by 1e3 radii: the same product (the FMM works in a centred
 * frame; the psi potential's |C| factors would otherwise cost digits). */
static void test_shift_invariance(void **state) {
  (void)state;
  const int L = 3;
  const size_t nf = 40, n = 4 * nf, len = n * hf__mp_nunk(L);
  double *x = malloc(3 * n * sizeof *x), *c = malloc(len * sizeof *c), *t = malloc(len * sizeof *t),
         *ref = malloc(len * sizeof *ref);
  assert_int_equal(fiber_cloud(nf, 0.2, 11, x), 0);
  uint64_t s = 5;
  for (size_t i = 0; i < len; ++i) c[i] = 2.0 * t_rand(&s) - 1.0;
  hf__mf *mf = make(L, HF__MF_FAR_FMM, 1e-8);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_galerkin_apply(mf, c, ref), HF_OK);
  for (size_t i = 0; i < 3 * n; ++i) x[i] += 1e3 * (double)(1 + i % 3);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
  const double err = rel2(len, t, ref);
  if (!(err < 1e-9)) print_error("shifted cloud: product differs by %.3g\n", err);
  assert_true(err < 1e-9);
  hf__mf_destroy(mf);
  free(x);
  free(c);
  free(t);
  free(ref);
}

/* Torque-free velocities with lubrication and the grand apply through the
 * FMM at its default tolerance against the dense path (dense LU of
 * (I + M_L Delta)): within 1e-6 relative, the bound. */
static void test_velocities_vs_dense(void **state) {
  (void)state;
  const int L = 3;
  const size_t nfs[] = {16, 32};
  for (int a = 0; a < 2; ++a) {
    const size_t n = 4 * nfs[a];
    double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u),
           *ref = malloc(3 * n * sizeof *ref);
    assert_int_equal(fiber_cloud(nfs[a], 0.2, 21 + (uint64_t)a, x), 0);
    uint64_t s = 9;
    for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * t_rand(&s) - 1.0 - (i % 3 == 2);
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    lub l = {0};
    assert_int_equal(lub_pairs(mp, n, x, 8.05, &l), 0);
    assert_int_equal(dense_lub(mp, n, x, &l, f, ref), 0);
    hf__mf *mf = make(L, HF__MF_FAR_FMM, 0.0);
    assert_int_equal(hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d), HF_OK);
    assert_int_equal(hf__mf_far_used(mf), 1);
    const int st = hf__mf_apply(mf, f, u);
    if (st) print_error("M = %zu: %s\n", n, hf__mf_message(mf));
    assert_int_equal(st, HF_OK);
    const double err = rel2(3 * n, u, ref);
    int relaxed = 0;
    const int prods = hf__mf_products(mf, &relaxed);
    print_message("M = %zu: velocities off by %.3g, %d iterations, %d products (%d relaxed)\n", n, err,
                  hf__mf_iterations(mf), prods, relaxed);
    if (!(err < 1e-6)) print_error("M = %zu, FMM far field: velocities off by %.3g\n", n, err);
    assert_true(err < 1e-6);
    /* the later GMRES iterations ran on a relaxed far field; the residual
     * that ended the solve was at full accuracy and meets the tolerance */
    assert_true(relaxed > 0 && relaxed < prods);
    assert_true(hf__mf_residual(mf) <= HF__MF_TOL);
    lub_free(&l);
    free(x);
    free(f);
    free(u);
    free(ref);
    hf__mp_destroy(mp);
    hf__mf_destroy(mf);
  }
}

static void test_grand_vs_dense(void **state) {
  (void)state;
  const int L = 2;
  const size_t nf = 12, n = 4 * nf, N6 = 6 * n;
  double *x = malloc(3 * n * sizeof *x), *ft = malloc(N6 * sizeof *ft), *uw = malloc(N6 * sizeof *uw),
         *M = malloc(N6 * N6 * sizeof *M), *ref = calloc(N6, sizeof *ref);
  assert_int_equal(fiber_cloud(nf, 0.2, 41, x), 0);
  uint64_t s = 13;
  for (size_t i = 0; i < N6; ++i) ft[i] = 2.0 * t_rand(&s) - 1.0;
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, L), HF_OK);
  assert_int_equal(hf__mp_grand(mp, n, x, M), HF_OK);
  for (size_t r = 0; r < N6; ++r)
    for (size_t k = 0; k < N6; ++k) ref[r] += M[r * N6 + k] * ft[k];
  hf__mf *mf = make(L, HF__MF_FAR_FMM, 1e-9);
  assert_int_equal(hf__mf_set_tolerance(mf, 1e-10), HF_OK);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_apply_grand(mf, ft, uw), HF_OK);
  const double err = rel2(N6, uw, ref);
  if (!(err < 1e-8)) print_error("grand apply through the FMM: off by %.3g\n", err);
  assert_true(err < 1e-8);
  hf__mp_destroy(mp);
  hf__mf_destroy(mf);
  free(x);
  free(ft);
  free(uw);
  free(M);
  free(ref);
}

/* The far-field product and the velocities on 1, 2 and 3 threads: the same
 * bits (rows written by one thread each, near pairs in a fixed order). */
static void test_threads_same_bits(void **state) {
  (void)state;
  const int L = 2;
  const size_t nf = 50, n = 4 * nf, len = n * hf__mp_nunk(L);
  double *x = malloc(3 * n * sizeof *x), *c = malloc(len * sizeof *c), *t1 = malloc(len * sizeof *t1),
         *t = malloc(len * sizeof *t), *f = malloc(3 * n * sizeof *f), *u1 = malloc(3 * n * sizeof *u1),
         *u = malloc(3 * n * sizeof *u);
  assert_int_equal(fiber_cloud(nf, 0.2, 17, x), 0);
  uint64_t s = 19;
  for (size_t i = 0; i < len; ++i) c[i] = 2.0 * t_rand(&s) - 1.0;
  for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * t_rand(&s) - 1.0;
  for (int th = 1; th <= 3; ++th) {
    hf__mf *mf = make(L, HF__MF_FAR_FMM, 1e-6);
    assert_int_equal(hf__mf_set_threads(mf, th), HF_OK);
    assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
    assert_int_equal(hf__mf_galerkin_apply(mf, c, th == 1 ? t1 : t), HF_OK);
    assert_int_equal(hf__mf_apply(mf, f, th == 1 ? u1 : u), HF_OK);
    if (th > 1) {
      assert_memory_equal(t, t1, len * sizeof *t);
      assert_memory_equal(u, u1, 3 * n * sizeof *u);
    }
    /* threads changed after the plan: the same again */
    assert_int_equal(hf__mf_set_threads(mf, 4 - th), HF_OK);
    assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
    assert_memory_equal(t, t1, len * sizeof *t);
    hf__mf_destroy(mf);
  }
  free(x);
  free(c);
  free(t1);
  free(t);
  free(f);
  free(u1);
  free(u);
}

/* auto: exact below HF__MF_FMM_MIN spheres, the FMM from there; setter errors. */
static void test_auto_and_errors(void **state) {
  (void)state;
  const size_t nf = HF__MF_FMM_MIN / 4 + 1, n = 4 * nf;
  double *x = malloc(3 * n * sizeof *x);
  assert_int_equal(fiber_cloud(nf, 0.2, 3, x), 0);
  hf__mf *mf = NULL;
  assert_int_equal(hf__mf_create(&mf, 1), HF_OK);
  assert_int_equal(hf__mf_prepare(mf, n - 8, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_far_used(mf), n - 8 >= HF__MF_FMM_MIN);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_far_used(mf), 1);
  assert_true(hf__mf_far_order(mf) > 0);
  assert_int_equal(hf__mf_set_far(mf, 7, 0.0), HF_EINVAL);
  assert_non_null(strstr(hf__mf_message(mf), "far-field mode"));
  assert_int_equal(hf__mf_set_far(mf, HF__MF_FAR_FMM, 1.5), HF_EINVAL);
  assert_int_equal(hf__mf_set_far(mf, HF__MF_FAR_FMM, -1e-6), HF_EINVAL);
  assert_int_equal(hf__mf_set_far(mf, HF__MF_FAR_FMM, NAN), HF_EINVAL);
  assert_non_null(strstr(hf__mf_message(mf), "tolerance"));
  /* a tolerance beyond the FMM's largest order: every pair exactly, not a weaker far field */
  assert_int_equal(hf__mf_set_far(mf, HF__MF_FAR_FMM, 1e-13), HF_OK);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_far_used(mf), 0);
  assert_int_equal(hf__mf_set_far(mf, HF__MF_FAR_EXACT, 0.0), HF_OK);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_far_used(mf), 0);
  hf__mf_destroy(mf);
  free(x);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_product_vs_exact), cmocka_unit_test(test_product_other_shapes),
      cmocka_unit_test(test_shift_invariance),
      cmocka_unit_test(test_velocities_vs_dense), cmocka_unit_test(test_grand_vs_dense),
      cmocka_unit_test(test_threads_same_bits), cmocka_unit_test(test_auto_and_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
