/* Threads in the matrix-free multipole engine (lib/multipole/galerkin_matfree.c):
 * the tiled, round-by-round G product against a pair-by-pair sum of the dense
 * pair blocks (every pair once, also with an odd number of tiles), and the
 * results of 1, 2 and 3 threads bit for bit equal (G product, velocities
 * with and without lubrication, the grand apply, pair data stored or partly
 * recomputed); the public setter hf_mobility_set_threads() and its errors;
 * the scene key threads. */
#include <lapacke.h>
#include <stdlib.h>
#include <string.h>

#include "test_util.h"
#include "fiber_cloud.h"
#include "matfree_ref.h"
#include "internal/galerkin.h"
#include "internal/jeffrey_onishi.h"
#include "internal/matfree.h"
#include "internal/scene_impl.h"

#ifndef HF_TEST_OPENMP
#define HF_TEST_OPENMP 0
#endif

enum { NF = 25, N = 4 * NF }; /* 100 beads: 7 tiles of HF__MF_TILE = 16, an odd count */

static void forces(size_t n, uint64_t seed, double *f) {
  uint64_t s = seed;
  for (size_t i = 0; i < 3 * n; ++i) f[i] = 2.0 * t_rand(&s) - 1.0 - (i % 3 == 2);
}

/* G c for the whole cloud, summed pair by pair in (i, j) order from the dense
 * pair blocks, the self blocks from a one-bead engine. */
static void reference_product(int L, size_t n, const double *x, const double *c, double *t) {
  const size_t NL = hf__mp_nunk(L);
  hf__mp *mp = NULL;
  hf__mf *one = NULL;
  assert_int_equal(hf__mp_create(&mp, L), HF_OK);
  assert_int_equal(hf__mf_create(&one, L), HF_OK);
  const double o[3] = {0, 0, 0};
  assert_int_equal(hf__mf_prepare(one, 1, o, 0, NULL, NULL, NULL), HF_OK);
  for (size_t i = 0; i < n; ++i) assert_int_equal(hf__mf_galerkin_apply(one, c + i * NL, t + i * NL), HF_OK);
  double *G = malloc(NL * NL * sizeof *G);
  assert_non_null(G);
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      const double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), e[3] = {d[0] / r, d[1] / r, d[2] / r};
      assert_int_equal(hf__mp_pair_block(mp, r, e, G), HF_OK); /* tests on i, sources on j */
      for (size_t p = 0; p < NL; ++p)
        for (size_t q = 0; q < NL; ++q) {
          t[i * NL + p] += G[p * NL + q] * c[j * NL + q];
          t[j * NL + q] += G[p * NL + q] * c[i * NL + p];
        }
    }
  free(G);
  hf__mf_destroy(one);
  hf__mp_destroy(mp);
}

static void test_tiled_product(void **state) {
  (void)state;
  const int L = 3;
  const size_t NL = hf__mp_nunk(L), nt = N * NL;
  double x[3 * N];
  assert_int_equal(fiber_cloud(NF, 0.2, 2024, x), 0);
  double *c = malloc(nt * sizeof *c), *t = malloc(nt * sizeof *t), *ref = malloc(nt * sizeof *ref),
         *t1 = malloc(nt * sizeof *t1);
  assert_true(c && t && ref && t1);
  uint64_t s = 5;
  for (size_t k = 0; k < nt; ++k) c[k] = 2.0 * t_rand(&s) - 1.0;
  reference_product(L, N, x, c, ref);
  hf__mf *mf = NULL;
  assert_int_equal(hf__mf_create(&mf, L), HF_OK);
  assert_int_equal(hf__mf_threads(mf), 1);
  for (int th = 1; th <= 3; ++th) {
    assert_int_equal(hf__mf_set_threads(mf, th), HF_OK);
    assert_int_equal(hf__mf_threads(mf), th);
    for (int part = 0; part <= 1; ++part) { /* all pair data stored; about 40 % stored, the rest recomputed */
      hf__mf_set_memory(mf, part ? (size_t)2000 * 416 * sizeof(double) : HF__MF_MEMORY);
      assert_int_equal(hf__mf_prepare(mf, N, x, 0, NULL, NULL, NULL), HF_OK);
      assert_int_equal(hf__mf_stored(mf), !part);
      assert_int_equal(hf__mf_galerkin_apply(mf, c, t), HF_OK);
      double e = 0.0, sc = 0.0;
      for (size_t k = 0; k < nt; ++k) {
        e = fmax(e, fabs(t[k] - ref[k]));
        sc = fmax(sc, fabs(ref[k]));
      }
      assert_true(sc > 0.1);
      assert_true(e < 1e-13 * sc); /* every pair once: a missed or doubled tile is O(1) off */
      if (th == 1 && !part) memcpy(t1, t, nt * sizeof *t);
      else assert_memory_equal(t, t1, nt * sizeof *t); /* same bits for any thread count and storage */
    }
  }
  assert_int_equal(hf__mf_set_threads(mf, 0), HF_EINVAL);
  assert_int_equal(hf__mf_set_threads(mf, HF__MF_MAX_THREADS + 1), HF_EINVAL);
  assert_int_equal(hf__mf_threads(mf), 3);
  hf__mf_destroy(mf);
  free(c);
  free(t);
  free(ref);
  free(t1);
}

/* Velocities (CG, and GMRES with lubrication) and the grand apply: the same
 * bits on 1..3 threads; the 1-thread velocities equal the dense lubrication
 * reference at a smaller size. */
static void test_velocities_any_threads(void **state) {
  (void)state;
  double x[3 * N], f[3 * N], ft[6 * N], u[3 * N], u1[3 * N], w[6 * N], w1[6 * N];
  assert_int_equal(fiber_cloud(NF, 0.2, 99, x), 0);
  forces(N, 11, f);
  forces(2 * N, 12, ft);
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, 3), HF_OK);
  lub l = {0};
  assert_int_equal(lub_pairs(mp, N, x, 6.0, &l), 0);
  assert_true(l.n > 0);
  for (int lubr = 0; lubr <= 1; ++lubr) {
    int it1 = 0;
    for (int th = 1; th <= 3; ++th) {
      hf__mf *mf = NULL;
      assert_int_equal(hf__mf_create(&mf, 3), HF_OK);
      assert_int_equal(hf__mf_set_threads(mf, th), HF_OK);
      assert_int_equal(hf__mf_prepare(mf, N, x, lubr ? l.n : 0, l.i, l.j, l.d), HF_OK);
      assert_int_equal(hf__mf_apply(mf, f, u), HF_OK);
      assert_int_equal(hf__mf_apply_grand(mf, ft, w), HF_OK);
      if (th == 1) {
        memcpy(u1, u, sizeof u);
        memcpy(w1, w, sizeof w);
        it1 = hf__mf_iterations(mf);
      } else {
        assert_memory_equal(u, u1, sizeof u);
        assert_memory_equal(w, w1, sizeof w);
        assert_int_equal(hf__mf_iterations(mf), it1);
      }
      hf__mf_destroy(mf);
    }
  }
  lub_free(&l);
  l = (lub){0};
  /* correctness on threads against the dense reference (32 beads: 2 tiles) */
  enum { n = 32 };
  double xs[3 * n], fs[3 * n], ref[3 * n], us[3 * n];
  assert_int_equal(fiber_cloud(n / 4, 0.2, 7, xs), 0);
  forces(n, 3, fs);
  assert_int_equal(lub_pairs(mp, n, xs, 6.0, &l), 0);
  assert_int_equal(dense_lub(mp, n, xs, &l, fs, ref), 0);
  hf__mf *mf = NULL;
  assert_int_equal(hf__mf_create(&mf, 3), HF_OK);
  assert_int_equal(hf__mf_set_threads(mf, 3), HF_OK);
  assert_int_equal(hf__mf_prepare(mf, n, xs, l.n, l.i, l.j, l.d), HF_OK);
  assert_int_equal(hf__mf_apply(mf, fs, us), HF_OK);
  double e = 0.0, sc = 0.0;
  for (size_t k = 0; k < 3 * n; ++k) {
    e = fmax(e, fabs(us[k] - ref[k]));
    sc = fmax(sc, fabs(ref[k]));
  }
  assert_true(e < 1e-7 * sc);
  hf__mf_destroy(mf);
  lub_free(&l);
  hf__mp_destroy(mp);
}

/* The public setter: default 1, range checked with a message, per handle, the
 * same velocities on any count, no settings change (no cache invalidation). */
static void test_public_threads(void **state) {
  (void)state;
  assert_int_equal(hf_mobility_threads_available(), HF_TEST_OPENMP);
  assert_int_equal(hf_mobility_set_threads(NULL, 2), HF_EINVAL);
  assert_int_equal(hf_mobility_threads(NULL), 0);
  enum { n = 48 };
  double x[3 * n], f[3 * n], u1[3 * n], u2[3 * n];
  assert_int_equal(fiber_cloud(n / 4, 0.2, 4242, x), 0);
  forces(n, 8, f);
  hf_mobility *m = NULL, *other = NULL;
  assert_int_equal(hf_mobility_create(&m, "multipole", 1.0, 1.0), HF_OK);
  assert_int_equal(hf_mobility_create(&other, "rp", 1.0, 1.0), HF_OK);
  assert_int_equal(hf_mobility_threads(m), 1);
  const char *msg = NULL;
  assert_int_equal(hf_mobility_set_threads(m, 0), HF_EINVAL);
  assert_int_equal(hf_mobility_last_error(m, &msg), HF_EINVAL);
  assert_non_null(strstr(msg, "thread count"));
  assert_int_equal(hf_mobility_set_threads(m, -3), HF_EINVAL);
  assert_int_equal(hf_mobility_set_threads(m, HF_MOBILITY_MAX_THREADS + 1), HF_EINVAL);
  assert_int_equal(hf_mobility_threads(m), 1);
  assert_int_equal(hf_mobility_set_solver(m, "iterative"), HF_OK);
  assert_int_equal(hf_mobility_apply(m, n, x, f, u1), HF_OK);
  const int it1 = hf_mobility_solver_iterations(m);
  assert_true(it1 > 2);
  /* a second handle on two threads, started cold like the first */
  hf_mobility *m2 = NULL;
  assert_int_equal(hf_mobility_create(&m2, "multipole", 1.0, 1.0), HF_OK);
  assert_int_equal(hf_mobility_set_threads(m2, 2), HF_OK);
  assert_int_equal(hf_mobility_threads(m2), 2);
  assert_int_equal(hf_mobility_threads(m), 1); /* per handle */
  assert_int_equal(hf_mobility_set_solver(m2, "iterative"), HF_OK);
  assert_int_equal(hf_mobility_apply(m2, n, x, f, u2), HF_OK);
  assert_int_equal(hf_mobility_solver_iterations(m2), it1);
  assert_memory_equal(u1, u2, sizeof u1);
  /* changed on a live handle: taken by the next apply, same numbers again */
  assert_int_equal(hf_mobility_set_threads(m, 3), HF_OK);
  assert_int_equal(hf_mobility_apply(m, n, x, f, u2), HF_OK);
  assert_true(fabs(u2[0] - u1[0]) <= 1e-7 * fabs(u1[0])); /* warm start: within the tolerance */
  assert_int_equal(hf_mobility_set_threads(other, 2), HF_OK); /* accepted by the other models */
  assert_int_equal(hf_mobility_threads(other), 2);
  hf_mobility_destroy(&m);
  hf_mobility_destroy(&m2);
  hf_mobility_destroy(&other);
}

/* Scene key threads: default 1, range checked, passed to the built mobility,
 * and outside the checkpoint fingerprint (a run resumes on another count, and
 * checkpoints written before the key existed keep their fingerprint). */
static void test_scene_key(void **state) {
  (void)state;
  hf_scene *sc = NULL;
  assert_int_equal(hf_scene_create(&sc), HF_OK);
  char v[32];
  assert_int_equal(hf_scene_get(sc, "threads", v, sizeof v), HF_OK);
  assert_string_equal(v, "1");
  const uint64_t fp = hf__scene_fingerprint(sc);
  assert_int_equal(hf_scene_set(sc, "threads", "0"), HF_EPARSE);
  assert_int_equal(hf_scene_set(sc, "threads", "2.5"), HF_EPARSE);
  assert_int_equal(hf_scene_set(sc, "threads", "257"), HF_EPARSE);
  assert_int_equal(hf_scene_set(sc, "threads", "4"), HF_OK);
  assert_int_equal(hf_scene_get(sc, "threads", v, sizeof v), HF_OK);
  assert_string_equal(v, "4");
  assert_true(hf__scene_fingerprint(sc) == fp);
  assert_int_equal(hf_scene_set(sc, "order", "2"), HF_OK); /* a key that counts does change it */
  assert_true(hf__scene_fingerprint(sc) != fp);
  hf_mobility *m = NULL;
  assert_int_equal(hf_scene_build_mobility(sc, &m), HF_OK);
  assert_int_equal(hf_mobility_threads(m), 4);
  hf_mobility_destroy(&m);
  hf_scene_destroy(&sc);
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_tiled_product),
    cmocka_unit_test(test_velocities_any_threads),
    cmocka_unit_test(test_public_threads),
    cmocka_unit_test(test_scene_key),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
