/* Tests of the matrix-free multipole engine (lib/multipole/galerkin_matfree.c)
 * and the cell lists (lib/multipole/cells.c) against the dense path:
 * the pair action against the dense pair blocks, velocities and whole matrices
 * against hf__mp_apply / hf__mp_translational (no lubrication), and against a
 * dense LU of (I + M_L Delta) v = M_L (F, 0) built here from hf__mp_grand and
 * the exact pair functions (lubrication); convergence with the tolerance, warm
 * start, stored vs recomputed pair data, error paths. */
#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

#include "test_util.h"
#include "fiber_cloud.h"
#include "matfree_ref.h"
#include "internal/cells.h"
#include "internal/galerkin.h"
#include "internal/jeffrey_onishi.h"
#include "internal/matfree.h"

static void cloud(size_t nf, double gap, uint64_t seed, double *x) { assert_int_equal(fiber_cloud(nf, gap, seed, x), 0); }

static void forces(size_t n, uint64_t seed, double *f) {
  uint64_t s = seed;
  for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * t_rand(&s) - 1.0;
  for (size_t i = 0; i < n; ++i) f[3 * i + 2] -= 1.0; /* gravity-like bias */
}

static double rel_err(size_t len, const double *a, const double *ref) {
  double e = 0.0, r = 0.0;
  for (size_t i = 0; i < len; ++i) {
    e = fmax(e, fabs(a[i] - ref[i]));
    r = fmax(r, fabs(ref[i]));
  }
  return e / r;
}

static hf__mf *make(int L) {
  hf__mf *mf = NULL;
  assert_int_equal(hf__mf_create(&mf, L), HF_OK);
  assert_non_null(mf);
  return mf;
}

/* ---- cell lists ---- */
static void test_cell_pairs(void **state) {
  (void)state;
  uint64_t s = 7;
  const size_t n = 300;
  double x[900];
  for (size_t i = 0; i < 3 * n; ++i) x[i] = 40.0 * t_rand(&s);
  x[0] = 1e4; /* one far outlier: the grid stays bounded */
  hf__pairs p = {0};
  for (double cut = 0.5; cut < 50; cut *= 3) {
    assert_int_equal(hf__cell_pairs(n, x, cut, &p), HF_OK);
    size_t k = 0;
    for (size_t i = 0; i < n; ++i)
      for (size_t j = i + 1; j < n; ++j) {
        const double d = sqrt((x[3 * i] - x[3 * j]) * (x[3 * i] - x[3 * j]) + (x[3 * i + 1] - x[3 * j + 1]) * (x[3 * i + 1] - x[3 * j + 1]) +
                              (x[3 * i + 2] - x[3 * j + 2]) * (x[3 * i + 2] - x[3 * j + 2]));
        if (d >= cut) continue;
        assert_true(k < p.n);
        assert_int_equal(p.i[k], i);
        assert_int_equal(p.j[k], j);
        assert_true(fabs(p.r[k] - d) < 1e-12);
        ++k;
      }
    assert_int_equal(k, p.n);
  }
  assert_int_equal(hf__cell_pairs(n, x, 0.0, &p), HF_EINVAL);
  x[4] = NAN;
  assert_int_equal(hf__cell_pairs(n, x, 1.0, &p), HF_EINVAL);
  hf__pairs_free(&p);
}

/* ---- the pair action equals the dense pair blocks ---- */
static void test_pair_action(void **state) {
  (void)state;
  for (int L = 1; L <= 5; ++L) {
    hf__mf *mf = make(L);
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    const size_t NL = hf__mp_nunk(L);
    const double x[6] = {0.3, -0.2, 0.1, 0.3 - 1.1, -0.2 + 1.7, 0.1 - 0.9}; /* r = 2.31 */
    assert_int_equal(hf__mf_prepare(mf, 2, x, 0, NULL, NULL, NULL), HF_OK);
    double *c = calloc(2 * NL, sizeof *c), *t = malloc(2 * NL * sizeof *t), *G = malloc(NL * NL * sizeof *G);
    const double d[3] = {x[0] - x[3], x[1] - x[4], x[2] - x[5]}, r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    const double e[3] = {d[0] / r, d[1] / r, d[2] / r};
    assert_int_equal(hf__mp_pair_block(mp, r, e, G), HF_OK); /* tests on 0, sources on 1 */
    double worst = 0.0, scale = 0.0;
    for (size_t q = 0; q < NL; ++q) {
      memset(c, 0, 2 * NL * sizeof *c);
      c[NL + q] = 1.0; /* unit density on sphere 1 */
      assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
      for (size_t p = 0; p < NL; ++p) {
        worst = fmax(worst, fabs(t[p] - G[p * NL + q]));
        scale = fmax(scale, fabs(G[p * NL + q]));
      }
      memset(c, 0, 2 * NL * sizeof *c);
      c[q] = 1.0; /* unit density on sphere 0: G_10 = G_01^T */
      assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
      for (size_t p = 0; p < NL; ++p) worst = fmax(worst, fabs(t[NL + p] - G[q * NL + p]));
    }
    assert_true(scale > 1e-3);
    assert_true(worst < 1e-14 * fmax(1.0, scale));
    free(c);
    free(t);
    free(G);
    hf__mp_destroy(mp);
    hf__mf_destroy(mf);
  }
}

/* ---- velocities equal the dense path, no lubrication, M = 8..64, L = 1..4 ---- */
static void test_velocities_plain(void **state) {
  (void)state;
  const size_t nfs[] = {2, 4, 8, 16};
  for (int L = 1; L <= 4; ++L)
    for (size_t a = 0; a < 4; ++a) {
      if (L == 4 && a == 3) continue; /* keep the dense reference cheap */
      const size_t n = 4 * nfs[a];
      double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u),
             *ref = malloc(3 * n * sizeof *ref);
      cloud(nfs[a], 0.2, 11 + a + 10 * (uint64_t)L, x);
      forces(n, 5 + a, f);
      hf__mp *mp = NULL;
      assert_int_equal(hf__mp_create(&mp, L), HF_OK);
      assert_int_equal(hf__mp_apply(mp, n, x, f, ref), HF_OK);
      hf__mf *mf = make(L);
      assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
      assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
      const double err = rel_err(3 * n, u, ref);
      if (!(err < 1e-8)) print_error("L = %d, M = %zu: relative error %.3g\n", L, n, err);
      assert_true(err < 1e-8);
      assert_true(hf__mf_iterations(mf) > 0 && hf__mf_iterations(mf) < 60);
      assert_true(hf__mf_clusters(mf) >= n / HF__MF_CLUSTER && hf__mf_clusters(mf) <= n);
      free(x);
      free(f);
      free(u);
      free(ref);
      hf__mp_destroy(mp);
      hf__mf_destroy(mf);
    }
}

/* ---- the whole 3M x 3M matrix via unit forces, with and without lubrication ---- */
static void test_whole_matrix(void **state) {
  (void)state;
  const size_t n = 8, N3 = 24;
  double x[24], f[24], u[24], Mref[576], uref[24];
  cloud(2, 0.3, 99, x);
  for (int L = 1; L <= 3; ++L) {
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    assert_int_equal(hf__mp_translational(mp, n, x, Mref), HF_OK);
    hf__mf *mf = make(L);
    assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
    double worst = 0.0, scale = 0.0;
    for (size_t c = 0; c < N3; ++c) {
      memset(f, 0, sizeof f);
      f[c] = 1.0;
      assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
      for (size_t r = 0; r < N3; ++r) {
        worst = fmax(worst, fabs(u[r] - Mref[r * N3 + c]));
        scale = fmax(scale, fabs(Mref[r * N3 + c]));
      }
    }
    assert_true(worst < 1e-8 * scale);
    /* with lubrication (pairs below 4 radii: the fiber bonds and more) */
    lub l = {0};
    assert_int_equal(lub_pairs(mp, n, x, 4.0, &l), 0);
    assert_true(l.n >= 6);
    assert_int_equal(hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d), HF_OK);
    worst = scale = 0.0;
    for (size_t c = 0; c < N3; ++c) {
      memset(f, 0, sizeof f);
      f[c] = 1.0;
      assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
      assert_int_equal(dense_lub(mp, n, x, &l, f, uref), 0);
      for (size_t r = 0; r < N3; ++r) {
        worst = fmax(worst, fabs(u[r] - uref[r]));
        scale = fmax(scale, fabs(uref[r]));
      }
    }
    if (!(worst < 1e-8 * scale)) print_error("L = %d lubrication matrix: %.3g of %.3g\n", L, worst, scale);
    assert_true(worst < 1e-8 * scale);
    lub_free(&l);
    hf__mp_destroy(mp);
    hf__mf_destroy(mf);
  }
}

/* ---- the grand mobility's apply: 6M x 6M by unit forces and torques ---- */
static void test_grand_apply(void **state) {
  (void)state;
  const size_t n = 8, N6 = 48;
  double x[24], ft[48], uw[48], *G = malloc(N6 * N6 * sizeof *G), *A = malloc(N6 * N6 * sizeof *A);
  lapack_int ip[48];
  cloud(2, 0.3, 5150, x);
  for (int L = 1; L <= 3; ++L) {
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    lub l = {0};
    assert_int_equal(lub_pairs(mp, n, x, 4.0, &l), 0);
    hf__mf *mf = make(L);
    for (int lubr = 0; lubr <= 1; ++lubr) {
      assert_int_equal(hf__mp_grand(mp, n, x, G), HF_OK);
      if (lubr) { /* corrected grand: (I + M_L Delta) X = M_L */
        for (size_t r = 0; r < N6; ++r)
          for (size_t c = 0; c < N6; ++c) A[r * N6 + c] = r == c;
        for (size_t q = 0; q < l.n; ++q) {
          const size_t b[2] = {6 * l.i[q], 6 * l.j[q]};
          for (size_t r = 0; r < N6; ++r)
            for (int c = 0; c < 12; ++c)
              for (int k = 0; k < 12; ++k) A[r * N6 + b[c / 6] + c % 6] += G[r * N6 + b[k / 6] + k % 6] * l.d[144 * q + 12 * k + c];
        }
        assert_int_equal(LAPACKE_dgesv(LAPACK_ROW_MAJOR, 48, 48, A, 48, ip, G, 48), 0);
      }
      assert_int_equal(hf__mf_prepare(mf, n, x, lubr ? l.n : 0, l.i, l.j, l.d), HF_OK);
      double worst = 0.0, scale = 0.0;
      for (size_t c = 0; c < N6; ++c) {
        memset(ft, 0, sizeof ft);
        ft[c] = 1.0;
        assert_int_equal(hf__mf_apply_grand(mf, ft, uw), HF_OK);
        for (size_t r = 0; r < N6; ++r) {
          worst = fmax(worst, fabs(uw[r] - G[r * N6 + c]));
          scale = fmax(scale, fabs(G[r * N6 + c]));
        }
      }
      if (!(worst < 1e-8 * scale)) print_error("L = %d lub %d grand: %.3g of %.3g\n", L, lubr, worst, scale);
      assert_true(worst < 1e-8 * scale);
    }
    lub_free(&l);
    hf__mp_destroy(mp);
    hf__mf_destroy(mf);
  }
  free(G);
  free(A);
}

/* ---- lubrication on, clouds M = 8..64, L = 1..4, including a near-contact pair ---- */
static void test_velocities_lubrication(void **state) {
  (void)state;
  const size_t nfs[] = {2, 4, 8, 16};
  for (int L = 1; L <= 4; ++L)
    for (size_t a = 0; a < 4; ++a) {
      if (L == 4 && a == 3) continue;
      const size_t n = 4 * nfs[a];
      double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u),
             *ref = malloc(3 * n * sizeof *ref);
      cloud(nfs[a], 0.2, 31 + a + 10 * (uint64_t)L, x);
      if (a == 1) { /* move fiber 1's first bead to a gap of 1e-6 from fiber 0's last bead along their line */
        const double *p = x + 9, *q = x + 12;
        double d[3] = {q[0] - p[0], q[1] - p[1], q[2] - p[2]}, r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int k = 0; k < 3; ++k) d[k] *= (2.0 + 1e-6) / r;
        const double shift[3] = {p[0] + d[0] - q[0], p[1] + d[1] - q[1], p[2] + d[2] - q[2]};
        for (int b = 4; b < 8; ++b)
          for (int k = 0; k < 3; ++k) x[3 * b + k] += shift[k];
        int ok = 1; /* the shifted fiber must not overlap others */
        for (int b = 4; b < 8; ++b)
          for (size_t c = 0; c < n; ++c) {
            if (c >= 4 && c < 8) continue;
            const double *s = x + 3 * b, *t = x + 3 * c;
            const double dd = sqrt((s[0] - t[0]) * (s[0] - t[0]) + (s[1] - t[1]) * (s[1] - t[1]) + (s[2] - t[2]) * (s[2] - t[2]));
            if (dd < 2.0 && !(b == 4 && c == 3)) ok = 0;
          }
        assert_true(ok);
      }
      forces(n, 9 + a, f);
      hf__mp *mp = NULL;
      assert_int_equal(hf__mp_create(&mp, L), HF_OK);
      lub l = {0};
      assert_int_equal(lub_pairs(mp, n, x, L == 1 ? 8.0 : 6.0, &l), 0);
      assert_int_equal(dense_lub(mp, n, x, &l, f, ref), 0);
      hf__mf *mf = make(L);
      assert_int_equal(hf__mf_prepare(mf, n, x, l.n, l.i, l.j, l.d), HF_OK);
      const int st = hf__mf_apply(mf, f, u);
      if (st) print_error("L = %d, M = %zu: %s\n", L, n, hf__mf_message(mf));
      assert_int_equal(st, HF_OK);
      const double err = rel_err(3 * n, u, ref);
      if (!(err < 1e-7)) print_error("L = %d, M = %zu lubrication: relative error %.3g (%d it)\n", L, n, err, hf__mf_iterations(mf));
      assert_true(err < 1e-7);
      assert_true(hf__mf_iterations(mf) > 0);
      lub_free(&l);
      free(x);
      free(f);
      free(u);
      free(ref);
      hf__mp_destroy(mp);
      hf__mf_destroy(mf);
    }
}

/* ---- the error follows the solver tolerance; warm start; stored = recomputed ---- */
static void test_tolerance_warm_storage(void **state) {
  (void)state;
  const size_t n = 32;
  double x[96], f[96], u[96], ref[96], v[96];
  cloud(8, 0.2, 77, x);
  forces(n, 3, f);
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, 3), HF_OK);
  lub l = {0};
  assert_int_equal(lub_pairs(mp, n, x, 6.0, &l), 0);
  for (int lubr = 0; lubr <= 1; ++lubr) {
    if (lubr) assert_int_equal(dense_lub(mp, n, x, &l, f, ref), 0);
    else assert_int_equal(hf__mp_apply(mp, n, x, f, ref), HF_OK);
    hf__mf *mf = make(3);
    double prev = 1.0;
    int prev_it = 0;
    for (double tol = 1e-3; tol > 1e-12; tol *= 1e-3) {
      assert_int_equal(hf__mf_set_tolerance(mf, tol), HF_OK);
      assert_int_equal(hf__mf_prepare(mf, n, x, lubr ? l.n : 0, l.i, l.j, l.d), HF_OK);
      hf__mf_reset(mf);
      assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
      const double err = rel_err(3 * n, u, ref);
      assert_true(err < 100 * tol);
      assert_true(err < prev || err < 1e-13);
      assert_true(hf__mf_iterations(mf) > prev_it);
      prev = err;
      prev_it = hf__mf_iterations(mf);
    }
    /* warm start: the same forces again need (almost) no iteration */
    assert_int_equal(hf__mf_set_tolerance(mf, 1e-9), HF_OK);
    assert_int_equal(hf__mf_apply(mf, f, v), HF_OK);
    assert_true(hf__mf_iterations(mf) <= 2);
    assert_true(rel_err(3 * n, v, u) < 1e-10);
    /* pair data recomputed every product instead of stored: same numbers */
    assert_true(hf__mf_stored(mf));
    hf__mf_reset(mf);
    assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
    hf__mf_set_memory(mf, 0);
    assert_int_equal(hf__mf_prepare(mf, n, x, lubr ? l.n : 0, l.i, l.j, l.d), HF_OK);
    assert_false(hf__mf_stored(mf));
    hf__mf_reset(mf);
    assert_int_equal(hf__mf_apply(mf, f, v), HF_OK);
    assert_true(rel_err(3 * n, v, u) < 1e-13);
    /* part stored, part recomputed */
    hf__mf_set_memory(mf, 300000);
    assert_int_equal(hf__mf_prepare(mf, n, x, lubr ? l.n : 0, l.i, l.j, l.d), HF_OK);
    assert_false(hf__mf_stored(mf));
    hf__mf_reset(mf);
    assert_int_equal(hf__mf_apply(mf, f, v), HF_OK);
    assert_true(rel_err(3 * n, v, u) < 1e-13);
    hf__mf_destroy(mf);
  }
  lub_free(&l);
  hf__mp_destroy(mp);
}

/* A prepared handle follows a new configuration (and keeps an identical one). */
static void test_reprepare(void **state) {
  (void)state;
  const size_t n = 16;
  double x[48], f[48], u[48], ref[48];
  cloud(4, 0.2, 606, x);
  forces(n, 1, f);
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, 2), HF_OK);
  hf__mf *mf = make(2);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
  for (int b = 4; b < 8; ++b) /* move one fiber by less than the gap */
    for (int k = 0; k < 3; ++k) x[3 * b + k] += 0.03 * (k - 1);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
  assert_int_equal(hf__mp_apply(mp, n, x, f, ref), HF_OK);
  assert_true(rel_err(3 * n, u, ref) < 1e-8);
  const int it = hf__mf_iterations(mf);
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_OK); /* same: kept */
  assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
  assert_true(hf__mf_iterations(mf) < it);
  x[0] = x[3] + 1.0, x[1] = x[4], x[2] = x[5]; /* an overlap: refused, and no stale answer after */
  assert_int_equal(hf__mf_prepare(mf, n, x, 0, NULL, NULL, NULL), HF_EDOMAIN);
  assert_int_equal(hf__mf_apply(mf, f, u), HF_EINVAL);
  hf__mf_destroy(mf);
  hf__mp_destroy(mp);
}

static void test_errors(void **state) {
  (void)state;
  hf__mf *mf = make(2);
  double x[9] = {0, 0, 0, 1.999, 0, 0, 10, 0, 0}, f[9] = {0}, u[9];
  assert_int_equal(hf__mf_prepare(mf, 3, x, 0, NULL, NULL, NULL), HF_EDOMAIN);
  assert_non_null(strstr(hf__mf_message(mf), "overlap"));
  x[3] = 2.0; /* touching is inside the method */
  assert_int_equal(hf__mf_prepare(mf, 3, x, 0, NULL, NULL, NULL), HF_OK);
  assert_int_equal(hf__mf_apply(mf, f, u), HF_OK); /* zero forces: zero velocities */
  for (int i = 0; i < 9; ++i) assert_true(u[i] == 0.0);
  f[2] = NAN;
  assert_int_equal(hf__mf_apply(mf, f, u), HF_EINVAL);
  x[4] = INFINITY;
  assert_int_equal(hf__mf_prepare(mf, 3, x, 0, NULL, NULL, NULL), HF_EINVAL);
  x[4] = 0.0;
  const size_t bi = 2, bj = 1;
  double d[144] = {0};
  assert_int_equal(hf__mf_prepare(mf, 3, x, 1, &bi, &bj, d), HF_EINVAL);
  assert_int_equal(hf__mf_set_tolerance(mf, 0.0), HF_EINVAL);
  assert_int_equal(hf__mf_set_tolerance(mf, 1.5), HF_EINVAL);
  hf__mf *bad = NULL;
  assert_int_equal(hf__mf_create(&bad, 0), HF_EINVAL);
  assert_null(bad);
  hf__mf_destroy(mf);
}

/* ---- the public evaluator: solver iterative against dense, auto = dense ---- */
static void test_public_solver(void **state) {
  (void)state;
  const size_t n = 48;
  double x[144], f[144], ud[144], ui[144], ua[144];
  cloud(12, 0.2, 4242, x);
  for (size_t i = 0; i < 3 * n; ++i) x[i] *= 0.5; /* radius 0.5: lengths in the caller's units */
  forces(n, 8, f);
  for (int lubr = 0; lubr <= 1; ++lubr) {
    hf_mobility *m = NULL;
    assert_int_equal(hf_mobility_create(&m, "multipole", 0.5, 1.3), HF_OK);
    assert_int_equal(hf_mobility_set_lubrication(m, lubr), HF_OK);
    assert_int_equal(hf_mobility_set_solver(m, "dense"), HF_OK);
    assert_string_equal(hf_mobility_solver(m, 10000), "dense");
    assert_int_equal(hf_mobility_apply(m, n, x, f, ud), HF_OK);
    assert_int_equal(hf_mobility_set_solver(m, "auto"), HF_OK);
    assert_string_equal(hf_mobility_solver(m, n), "dense");
    assert_int_equal(hf_mobility_apply(m, n, x, f, ua), HF_OK);
    assert_memory_equal(ua, ud, sizeof ud); /* auto below 256 beads: the dense path, bit for bit */
    assert_int_equal(hf_mobility_solver_iterations(m), 0);
    assert_int_equal(hf_mobility_set_solver(m, "iterative"), HF_OK);
    assert_string_equal(hf_mobility_solver(m, n), "iterative");
    assert_int_equal(hf_mobility_apply(m, n, x, f, ui), HF_OK);
    assert_true(hf_mobility_solver_iterations(m) > 0);
    assert_true(rel_err(3 * n, ui, ud) < 1e-7);
    /* the one tolerance: looser and tighter than the default, the error follows */
    double e_loose, e_tight;
    assert_int_equal(hf_mobility_set_solver_tolerance(m, 1e-3), HF_OK);
    assert_int_equal(hf_mobility_apply(m, n, x, f, ui), HF_OK);
    e_loose = rel_err(3 * n, ui, ud);
    assert_int_equal(hf_mobility_set_solver_tolerance(m, 1e-11), HF_OK);
    assert_int_equal(hf_mobility_apply(m, n, x, f, ui), HF_OK);
    e_tight = rel_err(3 * n, ui, ud);
    if (!(e_tight < 1e-10 && e_loose < 1e-3 && e_tight < e_loose))
      print_error("solver tolerance 1e-3: %.3g, 1e-11: %.3g\n", e_loose, e_tight);
    assert_true(e_tight < 1e-10 && e_loose < 1e-3 && e_tight < e_loose);
    assert_int_equal(hf_mobility_set_solver_tolerance(m, HF_MOBILITY_SOLVER_TOLERANCE), HF_OK);
    assert_int_equal(hf_mobility_far_field_order(m), 0); /* 48 beads: every pair exactly */
    /* the setting survives a change of order, and the 3n x 3n matrix from unit forces */
    assert_int_equal(hf_mobility_set_order(m, 2), HF_OK);
    assert_string_equal(hf_mobility_solver(m, 8), "iterative");
    double Mi[576], Md[576];
    assert_int_equal(hf_mobility_matrix(m, 8, x, Mi), HF_OK);
    assert_int_equal(hf_mobility_set_solver(m, "dense"), HF_OK);
    assert_int_equal(hf_mobility_matrix(m, 8, x, Md), HF_OK);
    assert_true(rel_err(576, Mi, Md) < 1e-7);
    assert_int_equal(hf_mobility_set_solver(m, "iterative"), HF_OK);
    double Gi[2304], Gd[2304];
    assert_int_equal(hf_mobility_grand_matrix(m, 8, x, Gi), HF_OK); /* from unit forces and torques */
    assert_int_equal(hf_mobility_set_solver(m, "dense"), HF_OK);
    assert_int_equal(hf_mobility_grand_matrix(m, 8, x, Gd), HF_OK);
    assert_true(rel_err(2304, Gi, Gd) < 1e-7);
    assert_int_equal(hf_mobility_set_solver(m, "iterative"), HF_OK);
    /* overlap reported by the iterative path too */
    double xo[6] = {0, 0, 0, 0.9, 0, 0}, fo[6] = {0, 0, 1, 0, 0, 1}, uo[6];
    assert_int_equal(hf_mobility_apply(m, 2, xo, fo, uo), HF_EDOMAIN);
    hf_mobility_destroy(&m);
  }
}

/* auto above 256 beads: the apply goes iterative, the matrix stays dense (bit for bit) */
static void test_auto_above_threshold(void **state) {
  (void)state;
  const size_t n = 300, N3 = 900;
  double *x = malloc(3 * n * sizeof *x), *f = malloc(3 * n * sizeof *f), *u = malloc(3 * n * sizeof *u),
         *ud = malloc(3 * n * sizeof *ud), *Ma = malloc(N3 * N3 * sizeof *Ma), *Md = malloc(N3 * N3 * sizeof *Md);
  cloud(75, 0.2, 300, x);
  forces(n, 2, f);
  hf_mobility *m = NULL;
  assert_int_equal(hf_mobility_create(&m, "multipole", 1.0, 1.0), HF_OK);
  assert_int_equal(hf_mobility_set_order(m, 1), HF_OK);
  assert_int_equal(hf_mobility_set_lubrication(m, 0), HF_OK);
  assert_string_equal(hf_mobility_solver(m, n), "iterative");
  assert_int_equal(hf_mobility_apply(m, n, x, f, u), HF_OK);
  assert_true(hf_mobility_solver_iterations(m) > 0);
  assert_int_equal(hf_mobility_matrix(m, n, x, Ma), HF_OK);
  assert_int_equal(hf_mobility_set_solver(m, "dense"), HF_OK);
  assert_int_equal(hf_mobility_matrix(m, n, x, Md), HF_OK);
  assert_memory_equal(Ma, Md, N3 * N3 * sizeof *Ma);
  assert_int_equal(hf_mobility_apply(m, n, x, f, ud), HF_OK);
  assert_true(rel_err(3 * n, u, ud) < 1e-7);
  hf_mobility_destroy(&m);
  free(x);
  free(f);
  free(u);
  free(ud);
  free(Ma);
  free(Md);
}

/* The scene key `solver` reaches the evaluator; unknown names are refused. */
static void test_scene_solver_key(void **state) {
  (void)state;
  hf_scene *sc = NULL;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  char buf[64];
  assert_int_equal(hf_scene_get(sc, "solver", buf, sizeof buf), HF_OK);
  assert_string_equal(buf, "auto");
  assert_int_equal(hf_scene_set(sc, "solver", "fast"), HF_EINVAL);
  assert_int_equal(hf_scene_set(sc, "solver", "iterative"), HF_OK);
  hf_mobility *m = NULL;
  assert_int_equal(hf_scene_build_mobility(sc, &m), HF_OK);
  assert_string_equal(hf_mobility_solver(m, 4), "iterative");
  hf_mobility_destroy(&m);
  /* solver_tolerance reaches the evaluator; out of range: refused by the key (<= 0) or the build */
  assert_int_equal(hf_scene_get(sc, "solver_tolerance", buf, sizeof buf), HF_OK);
  assert_true(strtod(buf, NULL) == HF_MOBILITY_SOLVER_TOLERANCE);
  assert_int_equal(hf_scene_set(sc, "solver_tolerance", "-1e-6"), HF_EINVAL);
  assert_int_equal(hf_scene_set(sc, "solver_tolerance", "1e-9"), HF_OK);
  assert_int_equal(hf_scene_build_mobility(sc, &m), HF_OK);
  assert_true(hf_mobility_solver_tolerance(m) == 1e-9);
  hf_mobility_destroy(&m);
  assert_int_equal(hf_scene_set(sc, "solver_tolerance", "0.5"), HF_OK);
  assert_int_equal(hf_scene_build_mobility(sc, &m), HF_EINVAL);
  assert_null(m);
  const char *msg = NULL;
  hf_scene_last_error(sc, &msg);
  assert_non_null(strstr(msg, "solver tolerance"));
  assert_int_equal(hf_scene_set(sc, "solver_tolerance", "1e-7"), HF_OK);
  assert_int_equal(hf_scene_set(sc, "mobility", "rp"), HF_OK); /* accepted and ignored by rp */
  assert_int_equal(hf_scene_build_mobility(sc, &m), HF_OK);
  assert_string_equal(hf_mobility_solver(m, 4), "");
  hf_mobility_destroy(&m);
  hf_scene_destroy(&sc);
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_cell_pairs),
    cmocka_unit_test(test_pair_action),
    cmocka_unit_test(test_velocities_plain),
    cmocka_unit_test(test_whole_matrix),
    cmocka_unit_test(test_grand_apply),
    cmocka_unit_test(test_velocities_lubrication),
    cmocka_unit_test(test_tolerance_warm_storage),
    cmocka_unit_test(test_reprepare),
    cmocka_unit_test(test_errors),
    cmocka_unit_test(test_public_solver),
    cmocka_unit_test(test_auto_above_threshold),
    cmocka_unit_test(test_scene_solver_key),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
