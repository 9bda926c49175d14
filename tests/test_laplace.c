/* Tests of the Laplace expansions and the fast multipole method
 * (lib/multipole/laplace.c) against direct sums of q/|x - y| and their
 * analytic gradients, finite differences, exactness of the translations
 * (re-expanding a polynomial, m2m of complete multipoles) and convergence with
 * the order; the FMM against the direct sum over far partners of the exact
 * point-to-point m2l, and its near/far partition against brute force. */
#include <stdlib.h>
#include <string.h>

#include "test_util.h"
#include "internal/laplace.h"

#define NC(p) hf__lap_ncoef(p)

static void rand_in_ball(uint64_t *s, double rho, double y[3]) {
  do {
    for (int k = 0; k < 3; ++k) y[k] = (2.0 * t_rand(s) - 1.0) * rho;
  } while (y[0] * y[0] + y[1] * y[1] + y[2] * y[2] > rho * rho);
}

static void rand_dir(uint64_t *s, double len, double d[3]) {
  rand_in_ball(s, 1.0, d);
  const double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  for (int k = 0; k < 3; ++k) d[k] *= len / r;
}

/* sum q_k / |x - y_k| and its gradient */
static void direct(size_t ns, const double *y, const double *q, const double x[3], double *phi, double g[3]) {
  *phi = 0.0;
  g[0] = g[1] = g[2] = 0.0;
  for (size_t k = 0; k < ns; ++k) {
    const double d[3] = {x[0] - y[3 * k], x[1] - y[3 * k + 1], x[2] - y[3 * k + 2]};
    const double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    *phi += q[k] / r;
    for (int c = 0; c < 3; ++c) g[c] -= q[k] * d[c] / (r * r * r);
  }
}

#define NS 12
typedef struct cluster {
  double y[3 * NS], q[NS];
} cluster;

/* NS charges within rho of the origin */
static cluster make_cluster(uint64_t *s, double rho) {
  cluster c;
  for (int k = 0; k < NS; ++k) {
    rand_in_ball(s, rho, c.y + 3 * k);
    c.q[k] = 2.0 * t_rand(s) - 1.0;
  }
  return c;
}

static double *multipole(int p, const cluster *c, const double centre[3]) {
  double *M = calloc(NC(p), sizeof *M);
  assert_non_null(M);
  for (int k = 0; k < NS; ++k) {
    const double y[3] = {c->y[3 * k] - centre[0], c->y[3 * k + 1] - centre[1], c->y[3 * k + 2] - centre[2]};
    hf__lap_p2m(p, c->q[k], y, M);
  }
  return M;
}

static void test_ncoef(void **state) {
  (void)state;
  for (int p = 0; p <= HF__LAP_PMAX; ++p) assert_int_equal(hf__lap_ncoef(p), (size_t)((p + 1) * (p + 1)));
}

/* p2m + m2p against the direct sum: error <= C (rho/r)^(p+1), decreasing with p */
static void test_p2m_m2p(void **state) {
  (void)state;
  uint64_t s = 11;
  const double rho = 1.0, r = 3.0, o[3] = {0, 0, 0};
  cluster c = make_cluster(&s, rho);
  double x[3];
  rand_dir(&s, r, x);
  double ref, gref[3], prev = INFINITY;
  direct(NS, c.y, c.q, x, &ref, gref);
  const double scale = fabs(ref) + 1e-3;
  for (int p = 0; p <= 24; p += 2) {
    double *M = multipole(p, &c, o);
    double phi = 0.0, g[3] = {0, 0, 0};
    hf__lap_m2p(p, M, x, &phi, g);
    const double e = fabs(phi - ref), ge = fmax(fabs(g[0] - gref[0]), fmax(fabs(g[1] - gref[1]), fabs(g[2] - gref[2])));
    const double bound = 4.0 * NS * pow(rho / r, p + 1) / (r - rho);
    if (!(e <= bound + 1e-14 * scale)) fail_msg("p %d: error %.3g > bound %.3g", p, e, bound);
    if (!(ge <= 4.0 * (p + 1) * bound / (r - rho) + 1e-13 * scale)) fail_msg("p %d: gradient error %.3g", p, ge);
    if (p >= 2 && p <= 16) assert_true(e < prev); /* still above round-off */
    prev = e;
    free(M);
  }
  assert_true(prev < 1e-11 * scale);
}

/* value and gradient: gradients against central differences of the values */
static void test_gradients_fd(void **state) {
  (void)state;
  uint64_t s = 5;
  const int p = 10;
  double *A = calloc(NC(p), sizeof *A);
  assert_non_null(A);
  for (size_t k = 0; k < NC(p); ++k) A[k] = 2.0 * t_rand(&s) - 1.0;
  for (int t = 0; t < 4; ++t) {
    double x[3], fd[3], g[3] = {0, 0, 0}, phi = 0.0;
    /* local expansion: any x (a polynomial) */
    rand_in_ball(&s, 0.8, x);
    hf__lap_l2p(p, A, x, &phi, g);
    double g2[3] = {0, 0, 0}, phi2 = 0.0;
    hf__lap_l2p(p, A, x, &phi2, NULL);
    assert_true(phi2 == phi);
    (void)g2;
    const double h = 1e-5;
    for (int c = 0; c < 3; ++c) {
      double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]}, vp = 0.0, vm = 0.0;
      xp[c] += h;
      xm[c] -= h;
      hf__lap_l2p(p, A, xp, &vp, NULL);
      hf__lap_l2p(p, A, xm, &vm, NULL);
      fd[c] = (vp - vm) / (2 * h);
    }
    for (int c = 0; c < 3; ++c) assert_close(g[c], fd[c], 1e-7 * (1.0 + fabs(fd[c])));
    /* multipole expansion, outside its radius */
    rand_dir(&s, 1.5 + t, x);
    phi = 0.0;
    g[0] = g[1] = g[2] = 0.0;
    hf__lap_m2p(p, A, x, &phi, g);
    for (int c = 0; c < 3; ++c) {
      double xp[3] = {x[0], x[1], x[2]}, xm[3] = {x[0], x[1], x[2]}, vp = 0.0, vm = 0.0;
      xp[c] += h;
      xm[c] -= h;
      hf__lap_m2p(p, A, xp, &vp, NULL);
      hf__lap_m2p(p, A, xm, &vm, NULL);
      fd[c] = (vp - vm) / (2 * h);
    }
    for (int c = 0; c < 3; ++c) assert_close(g[c], fd[c], 1e-7 * (1.0 + fabs(fd[c])));
  }
  free(A);
}

/* p2m + m2l + l2p against the direct sum, at points within the local radius */
static void test_m2l_l2p(void **state) {
  (void)state;
  uint64_t s = 17;
  const double rho = 1.0, o[3] = {0, 0, 0};
  cluster c = make_cluster(&s, rho);
  double d[3];
  rand_dir(&s, 5.0, d); /* target centre */
  double x[3][3];
  for (int t = 0; t < 3; ++t) rand_in_ball(&s, 1.0, x[t]);
  double prev = INFINITY;
  for (int p = 1; p <= 20; ++p) {
    double *M = multipole(p, &c, o), *L = calloc(NC(p), sizeof *L);
    assert_non_null(L);
    hf__lap_m2l(p, p, 1, M, d, L);
    double emax = 0.0, ref_scale = 0.0;
    for (int t = 0; t < 3; ++t) {
      const double xa[3] = {d[0] + x[t][0], d[1] + x[t][1], d[2] + x[t][2]};
      double ref, gref[3], phi = 0.0, g[3] = {0, 0, 0};
      direct(NS, c.y, c.q, xa, &ref, gref);
      hf__lap_l2p(p, L, x[t], &phi, g);
      emax = fmax(emax, fabs(phi - ref));
      for (int k = 0; k < 3; ++k) emax = fmax(emax, fabs(g[k] - gref[k]));
      ref_scale = fmax(ref_scale, fabs(ref));
    }
    /* |x| + rho <= 2, |d| = 5: ratio 2/5 */
    const double bound = 50.0 * NS * (p + 1) * pow(2.0 / 5.0, p + 1);
    if (!(emax <= bound)) fail_msg("p %d: error %.3g > %.3g", p, emax, bound);
    if (p <= 18) assert_true(emax < prev || emax < 1e-13);
    prev = emax;
    free(M);
    free(L);
  }
  assert_true(prev < 1e-8);
}

/* m2l is exact in the orders it receives: padding M with zero orders or
 * asking more local orders does not change the coefficients up to pl; the
 * field of a finite multipole (m2p) is reproduced near the target centre;
 * nv expansions equal separate calls bit for bit. */
static void test_m2l_exact(void **state) {
  (void)state;
  uint64_t s = 23;
  const int pm = 5, pl = 7, extra = 6;
  double *M = calloc(3 * NC(pm + extra), sizeof *M), *Mp = calloc(NC(pm + extra), sizeof *Mp);
  double *L1 = calloc(3 * NC(pl + extra), sizeof *L1), *L2 = calloc(NC(pl + extra), sizeof *L2);
  double *L3 = calloc(NC(pl), sizeof *L3);
  assert_true(M && Mp && L1 && L2 && L3);
  for (size_t k = 0; k < 3 * NC(pm); ++k) M[k] = 2.0 * t_rand(&s) - 1.0;
  memcpy(Mp, M, NC(pm) * sizeof *M);
  double d[3];
  rand_dir(&s, 4.0, d);
  hf__lap_m2l(pm, pl, 3, M, d, L1);
  hf__lap_m2l(pm + extra, pl + extra, 1, Mp, d, L2); /* zero orders above pm */
  for (size_t k = 0; k < NC(pl); ++k) assert_close(L2[k], L1[k], 1e-13 * (1.0 + fabs(L1[k])));
  for (int v = 0; v < 3; ++v) {
    memset(L3, 0, NC(pl) * sizeof *L3);
    hf__lap_m2l(pm, pl, 1, M + v * NC(pm), d, L3);
    assert_memory_equal(L3, L1 + v * NC(pl), NC(pl) * sizeof *L3);
  }
  /* Taylor: the local expansion of order q of the finite multipole field
   * reproduces it to O((|z|/|d|)^(q+1)) */
  double prev = INFINITY;
  for (int q = 2; q <= 16; q += 2) {
    double *L = calloc(NC(q), sizeof *L);
    assert_non_null(L);
    hf__lap_m2l(pm, q, 1, M, d, L);
    const double z[3] = {0.3, -0.4, 0.5};
    const double xa[3] = {d[0] + z[0], d[1] + z[1], d[2] + z[2]};
    double ref = 0.0, gref[3] = {0, 0, 0}, phi = 0.0, g[3] = {0, 0, 0};
    hf__lap_m2p(pm, M, xa, &ref, gref);
    hf__lap_l2p(q, L, z, &phi, g);
    const double e = fabs(phi - ref) + fabs(g[0] - gref[0]) + fabs(g[1] - gref[1]) + fabs(g[2] - gref[2]);
    assert_true(e < prev || e < 1e-12);
    prev = e;
    free(L);
  }
  assert_true(prev < 1e-6);
  free(M);
  free(Mp);
  free(L1);
  free(L2);
  free(L3);
}

/* The rotation M2L equals the direct one (to round-off), for all order
 * pairs and directions, including both poles and the axes; nv = 5 expansions
 * (a full block of four and a partial one). */
static void test_m2l_rotation(void **state) {
  (void)state;
  uint64_t s = 29;
  const int pairs[][2] = {{0, 0}, {0, 5}, {4, 6}, {6, 4}, {8, 8}, {12, 12}, {20, 15}, {HF__LAP_PMAX, HF__LAP_PMAX}};
  const double dirs[][3] = {{0, 0, 1}, {0, 0, -1}, {1, 0, 0}, {0, -1, 0}, {1e-9, 0, 1}, {-1e-9, 1e-9, -1}, {0.3, -0.5, 0.8}};
  for (size_t c = 0; c < sizeof pairs / sizeof pairs[0]; ++c) {
    const int pm = pairs[c][0], pl = pairs[c][1], q = pm > pl ? pm : pl;
    double *M = malloc(5 * NC(pm) * sizeof *M), *L1 = malloc(5 * NC(pl) * sizeof *L1),
           *L2 = malloc(5 * NC(pl) * sizeof *L2), *w = malloc(hf__lap_rot_work(q) * sizeof *w);
    assert_true(M && L1 && L2 && w);
    memset(M, 0, 5 * NC(pm) * sizeof *M);
    for (int v = 0; v < 5; ++v) { /* charges */
      const cluster cl = make_cluster(&s, 0.5); /* well-conditioned sums up to degree 80 */
      for (int k = 0; k < NS; ++k) hf__lap_p2m(pm, cl.q[k], cl.y + 3 * k, M + v * NC(pm));
    }
    for (size_t t = 0; t < sizeof dirs / sizeof dirs[0] + 3; ++t) {
      double d[3];
      if (t < sizeof dirs / sizeof dirs[0]) {
        const double *u = dirs[t], nu = sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
        for (int k = 0; k < 3; ++k) d[k] = 3.0 * u[k] / nu;
      } else
        rand_dir(&s, 2.0 + t, d);
      for (size_t k = 0; k < 5 * NC(pl); ++k) L1[k] = L2[k] = 0.5; /* both add */
      hf__lap_m2l(pm, pl, 5, M, d, L1);
      hf__lap_m2l_rot(pm, pl, 5, M, d, L2, w);
      for (int v = 0; v < 5; ++v)
        for (int n = 0; n <= pl; ++n) { /* degree by degree: their scales differ by orders of magnitude */
          const double *a = L1 + v * NC(pl) + n * n, *b = L2 + v * NC(pl) + n * n;
          double scale = 0.0;
          for (int k = 0; k < 2 * n + 1; ++k) scale = fmax(scale, fabs(a[k] - 0.5));
          for (int k = 0; k < 2 * n + 1; ++k)
            if (!(fabs(a[k] - b[k]) <= 2e-15 * (pm + pl + 2) * (pm + pl + 2) * scale))
              fail_msg("pm %d pl %d d (%g %g %g): degree %d: %.17g vs %.17g", pm, pl, d[0], d[1], d[2], n, b[k], a[k]);
        }
    }
    free(M);
    free(L1);
    free(L2);
    free(w);
  }
}

/* m2m is exact: the charges' multipole about the parent equals the sum of
 * their multipoles about two child centres moved there. */
static double *random_src(size_t len, uint64_t *s); /* below */

static void test_m2m(void **state) {
  (void)state;
  uint64_t s = 31;
  const int p = 12;
  const double c1[3] = {0.4, -0.2, 0.3}, c2[3] = {-0.5, 0.1, -0.2}, o[3] = {0, 0, 0};
  cluster a = make_cluster(&s, 0.5), b = make_cluster(&s, 0.5);
  for (int k = 0; k < NS; ++k)
    for (int c = 0; c < 3; ++c) {
      a.y[3 * k + c] += c1[c];
      b.y[3 * k + c] += c2[c];
    }
  double *Ma = multipole(p, &a, c1), *Mb = multipole(p, &b, c2), *Pa = multipole(p, &a, o), *Pb = multipole(p, &b, o);
  double *P = calloc(2 * NC(p), sizeof *P);
  assert_non_null(P);
  double *Mab = calloc(2 * NC(p), sizeof *Mab);
  assert_non_null(Mab);
  memcpy(Mab, Ma, NC(p) * sizeof *Ma);
  memcpy(Mab + NC(p), Mb, NC(p) * sizeof *Mb);
  /* nv = 2 about c1 is a's and b's multipoles (b moved from c2 to c1 first) */
  hf__lap_m2m(p, 1, Ma, c1, P);
  hf__lap_m2m(p, 1, Mb, c2, P);
  double scale = 0.0;
  for (size_t k = 0; k < NC(p); ++k) scale = fmax(scale, fabs(Pa[k] + Pb[k]));
  for (size_t k = 0; k < NC(p); ++k) assert_close(P[k], Pa[k] + Pb[k], 1e-13 * scale);
  /* two expansions at once: b moved to c1 by m2m equals p2m about c1 */
  double *Mb1 = multipole(p, &b, c1);
  const double d21[3] = {c2[0] - c1[0], c2[1] - c1[1], c2[2] - c1[2]};
  double *Q = calloc(2 * NC(p), sizeof *Q);
  assert_non_null(Q);
  memcpy(Mab + NC(p), Mb, NC(p) * sizeof *Mb);
  memcpy(Mab, Mb, NC(p) * sizeof *Mb);
  hf__lap_m2m(p, 2, Mab, d21, Q);
  for (size_t k = 0; k < NC(p); ++k) {
    assert_close(Q[k], Mb1[k], 1e-13 * scale);
    assert_true(Q[k] == Q[NC(p) + k]);
  }
  /* four expansions at once (the vector-lane path) are four single ones, bit
   * for bit, for M2M and L2L */
  {
    double *M4 = random_src(4 * NC(p), &s), *R4 = calloc(4 * NC(p), sizeof *R4), *R1 = calloc(4 * NC(p), sizeof *R1);
    assert_true(M4 && R4 && R1);
    hf__lap_m2m(p, 4, M4, d21, R4);
    for (int v = 0; v < 4; ++v) hf__lap_m2m(p, 1, M4 + v * NC(p), d21, R1 + v * NC(p));
    assert_memory_equal(R4, R1, 4 * NC(p) * sizeof *R4);
    memset(R4, 0, 4 * NC(p) * sizeof *R4);
    memset(R1, 0, 4 * NC(p) * sizeof *R1);
    hf__lap_l2l(p, p, 4, M4, d21, R4);
    for (int v = 0; v < 4; ++v) hf__lap_l2l(p, p, 1, M4 + v * NC(p), d21, R1 + v * NC(p));
    assert_memory_equal(R4, R1, 4 * NC(p) * sizeof *R4);
    free(M4);
    free(R4);
    free(R1);
  }
  free(Ma);
  free(Mb);
  free(Pa);
  free(Pb);
  free(P);
  free(Mab);
  free(Mb1);
  free(Q);
}

/* l2l re-expands a polynomial exactly (pc = pp); truncated to pc < pp it
 * keeps the first coefficients; a chain p2m -> m2m -> m2l -> l2l -> l2p
 * converges to the direct sum. */
static void test_l2l(void **state) {
  (void)state;
  uint64_t s = 37;
  const int pp = 9, pc = 5;
  double *L = calloc(2 * NC(pp), sizeof *L), *C = calloc(2 * NC(pp), sizeof *C), *T = calloc(2 * NC(pc), sizeof *T);
  assert_true(L && C && T);
  for (size_t k = 0; k < 2 * NC(pp); ++k) L[k] = 2.0 * t_rand(&s) - 1.0;
  const double d[3] = {0.3, -0.25, 0.4};
  hf__lap_l2l(pp, pp, 2, L, d, C);
  hf__lap_l2l(pp, pc, 2, L, d, T);
  for (int t = 0; t < 5; ++t) {
    double z[3], phi = 0.0, g[3] = {0, 0, 0}, ref = 0.0, gref[3] = {0, 0, 0};
    rand_in_ball(&s, 0.6, z);
    const double za[3] = {z[0] + d[0], z[1] + d[1], z[2] + d[2]};
    hf__lap_l2p(pp, L + NC(pp), za, &ref, gref);
    hf__lap_l2p(pp, C + NC(pp), z, &phi, g);
    assert_close(phi, ref, 1e-12 * (1.0 + fabs(ref)));
    for (int c = 0; c < 3; ++c) assert_close(g[c], gref[c], 1e-11 * (1.0 + fabs(gref[c])));
  }
  for (int v = 0; v < 2; ++v)
    for (size_t k = 0; k < NC(pc); ++k) assert_close(T[v * NC(pc) + k], C[v * NC(pp) + k], 1e-13 * (1.0 + fabs(C[k])));
  free(L);
  free(C);
  free(T);

  /* chain */
  const double child[3] = {0.5, 0.2, -0.3}, tparent[3] = {6.0, -1.0, 2.0}, tchild[3] = {0.6, -0.5, 0.3};
  cluster c = make_cluster(&s, 0.6);
  for (int k = 0; k < NS; ++k)
    for (int q = 0; q < 3; ++q) c.y[3 * k + q] += child[q];
  const double x[3] = {tparent[0] + tchild[0] + 0.2, tparent[1] + tchild[1] - 0.1, tparent[2] + tchild[2] + 0.15};
  double ref, gref[3], prev = INFINITY;
  direct(NS, c.y, c.q, x, &ref, gref);
  for (int p = 2; p <= 20; p += 3) {
    double *Mc = multipole(p, &c, child), *Mr = calloc(NC(p), sizeof *Mr), *Lp = calloc(NC(p), sizeof *Lp),
           *Lc = calloc(NC(p), sizeof *Lc);
    assert_true(Mr && Lp && Lc);
    hf__lap_m2m(p, 1, Mc, child, Mr);
    hf__lap_m2l(p, p, 1, Mr, tparent, Lp);
    hf__lap_l2l(p, p, 1, Lp, tchild, Lc);
    const double z[3] = {0.2, -0.1, 0.15};
    double phi = 0.0, g[3] = {0, 0, 0};
    hf__lap_l2p(p, Lc, z, &phi, g);
    const double e = fabs(phi - ref) + fabs(g[0] - gref[0]) + fabs(g[1] - gref[1]) + fabs(g[2] - gref[2]);
    assert_true(e < prev || e < 1e-13);
    prev = e;
    free(Mc);
    free(Mr);
    free(Lp);
    free(Lc);
  }
  assert_true(prev < 1e-9);
}

/* ---- fast multipole method ---- */

static hf__fmm *fmm_new(void) {
  hf__fmm *f = NULL;
  assert_int_equal(hf__fmm_create(&f), HF_OK);
  assert_non_null(f);
  return f;
}

/* n points: uniform in a ball of radius R */
static double *ball(size_t n, double R, uint64_t *s) {
  double *x = malloc(3 * n * sizeof *x);
  assert_non_null(x);
  for (size_t i = 0; i < n; ++i) rand_in_ball(s, R, x + 3 * i);
  return x;
}

static double *random_src(size_t len, uint64_t *s) {
  double *v = malloc(len * sizeof *v);
  assert_non_null(v);
  for (size_t k = 0; k < len; ++k) v[k] = 2.0 * t_rand(s) - 1.0;
  return v;
}

static double dist(const double *a, const double *b) {
  const double d[3] = {a[0] - b[0], a[1] - b[1], a[2] - b[2]};
  return sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
}

/* The near pairs: sorted, i < j, no repeats, and every pair that fails the
 * criterion even as two single points (2 rad > theta |x_i - x_j|, or
 * coincident) among them; leaves that fail it are near as a whole, so there
 * may be more. */
static void check_near(const hf__fmm *f, size_t n, const double *x, double rad, double theta) {
  const size_t *pi, *pj;
  const size_t nn = hf__fmm_near(f, &pi, &pj);
  unsigned char *isnear = calloc(n * n + 1, 1);
  assert_non_null(isnear);
  for (size_t k = 0; k < nn; ++k) {
    assert_true(pi[k] < pj[k] && pj[k] < n);
    if (k > 0) assert_true(pi[k - 1] < pi[k] || (pi[k - 1] == pi[k] && pj[k - 1] < pj[k]));
    isnear[pi[k] * n + pj[k]] = 1;
  }
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      const double D = dist(x + 3 * i, x + 3 * j);
      if ((D == 0.0 || 2 * rad > theta * D) && !isnear[i * n + j])
        fail_msg("pair (%zu, %zu) at %g missing from the %zu near pairs", i, j, D, nn);
    }
  free(isnear);
}

/* The exact reference: target i gets sum over its far partners j of
 * m2l(ps -> pt) of j's multipoles (the plan's near pairs excluded). */
static double *far_reference(const hf__fmm *f, size_t n, const double *x, int ps, int pt, int nv, const double *src) {
  const size_t ns = nv * NC(ps), nt = nv * NC(pt);
  const size_t *pi, *pj;
  const size_t nn = hf__fmm_near(f, &pi, &pj);
  unsigned char *isnear = calloc(n * n + 1, 1);
  double *ref = calloc(n * nt + 1, sizeof *ref);
  assert_true(isnear && ref);
  for (size_t k = 0; k < nn; ++k) isnear[pi[k] * n + pj[k]] = isnear[pj[k] * n + pi[k]] = 1;
  for (size_t i = 0; i < n; ++i)
    for (size_t j = 0; j < n; ++j) {
      if (i == j || isnear[i * n + j]) continue;
      const double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      hf__lap_m2l(ps, pt, nv, src + j * ns, d, ref + i * nt);
    }
  free(isnear);
  return ref;
}

/* max |a - ref| / max |ref| */
static double max_rel(size_t len, const double *a, const double *ref) {
  double e = 0.0, r = 0.0;
  for (size_t k = 0; k < len; ++k) {
    e = fmax(e, fabs(a[k] - ref[k]));
    r = fmax(r, fabs(ref[k]));
  }
  return r > 0.0 ? e / r : e;
}

/* Every ordered pair exactly once: with a unit charge at one source only,
 * target i receives 1/|x_i - x_j| when (i, j) is far and exactly 0 when it is
 * near or i = j (a double count would give 2, a missing pair 0). */
static void test_fmm_partition(void **state) {
  (void)state;
  uint64_t s = 41;
  const size_t n = 80;
  double *x = ball(n, 14.0, &s);
  memcpy(x + 3, x, 3 * sizeof *x); /* a coincident pair */
  hf__fmm *f = fmm_new();
  const double theta = 0.4, rad = 1.0;
  assert_int_equal(hf__fmm_plan(f, n, x, rad, 0, 0, 12, theta, 1, 3), HF_OK);
  check_near(f, n, x, rad, theta);
  const size_t *pi, *pj;
  const size_t nn = hf__fmm_near(f, &pi, &pj);
  assert_true(nn > 0 && nn < n * (n - 1) / 2);
  double *src = calloc(n, sizeof *src), *tgt = malloc(n * sizeof *tgt);
  assert_true(src && tgt);
  for (size_t j = 0; j < n; ++j) {
    src[j] = 1.0;
    assert_int_equal(hf__fmm_eval(f, src, tgt), HF_OK);
    for (size_t i = 0; i < n; ++i) {
      int near = i == j;
      for (size_t k = 0; k < nn; ++k) near |= (pi[k] == i && pj[k] == j) || (pi[k] == j && pj[k] == i);
      if (near) {
        if (tgt[i] != 0.0) fail_msg("near pair (%zu, %zu) got far field %g", i, j, tgt[i]);
      } else {
        const double v = tgt[i] * dist(x + 3 * i, x + 3 * j);
        if (!(fabs(v - 1.0) < 1e-3)) fail_msg("far pair (%zu, %zu): r * field = %.17g", i, j, v);
      }
    }
    src[j] = 0.0;
  }
  free(src);
  free(tgt);
  free(x);
  hf__fmm_destroy(f);
}

/* Far field against the exact reference (of each leaf size's near pairs:
 * leaves that fail the criterion are near as a whole), error below
 * C theta^(p+1) and decreasing with p; bit-identical repeated evaluations
 * and re-plans. */
static void test_fmm_accuracy(void **state) {
  (void)state;
  uint64_t s = 43;
  const size_t n = 300;
  const int ps = 4, pt = 6, nv = 2;
  double *x = ball(n, 6.0 * cbrt((double)n) * 0.62, &s); /* mean spacing ~6 */
  double *src = random_src(n * nv * NC(ps), &s);
  double *tgt = malloc(n * nv * NC(pt) * sizeof *tgt), *tgt2 = malloc(n * nv * NC(pt) * sizeof *tgt2);
  assert_true(tgt && tgt2);
  hf__fmm *f = fmm_new();
  const double theta = 0.5;
  size_t leaves[2] = {1, 8};
  double *ref = NULL;
  for (int l = 0; l < 2; ++l) {
    double prev = INFINITY;
    free(ref);
    ref = NULL;
    for (int p = 6; p <= 14; p += 4) {
      assert_int_equal(hf__fmm_plan(f, n, x, 1.0, ps, pt, p, theta, nv, leaves[l]), HF_OK);
      if (p == 6) check_near(f, n, x, 1.0, theta); /* the near pairs depend on the leaf size only */
      if (!ref) ref = far_reference(f, n, x, ps, pt, nv, src);
      assert_true(hf__fmm_m2l_count(f) > 0);
      assert_int_equal(hf__fmm_eval(f, src, tgt), HF_OK);
      const double e = max_rel(n * nv * NC(pt), tgt, ref);
      /* the constant grows with the points an expansion gathers (leaf 16:
       * cell-cell translations of 16 points' multipoles each) */
      const double bound = 20.0 * (double)leaves[l] * pow(theta, p + 1);
      if (!(e <= bound)) fail_msg("leaf %zu p %d: error %.3g > %.3g", leaves[l], p, e, bound);
      if (!(e < prev || e < 1e-13)) fail_msg("leaf %zu p %d: error %.3g not below %.3g", leaves[l], p, e, prev);
      prev = e;
      assert_int_equal(hf__fmm_eval(f, src, tgt2), HF_OK);
      assert_memory_equal(tgt, tgt2, n * nv * NC(pt) * sizeof *tgt);
    }
  }
  free(ref);
  /* the direct O(p^4) M2L gives the same far field to round-off */
  hf__fmm_set_rotation(f, 0);
  assert_int_equal(hf__fmm_eval(f, src, tgt2), HF_OK);
  assert_true(max_rel(n * nv * NC(pt), tgt2, tgt) < 1e-13);
  hf__fmm_set_rotation(f, 1);
  /* re-plan from another handle: the same bits */
  hf__fmm *g = fmm_new();
  assert_int_equal(hf__fmm_plan(g, n, x, 1.0, ps, pt, 14, theta, nv, 8), HF_OK);
  assert_int_equal(hf__fmm_eval(g, src, tgt2), HF_OK);
  assert_memory_equal(tgt, tgt2, n * nv * NC(pt) * sizeof *tgt);
  hf__fmm_destroy(g);
  free(x);
  free(src);
  free(tgt);
  free(tgt2);
  hf__fmm_destroy(f);
}

/* One configuration: the near pairs, the far field against the reference. */
static void check_config(hf__fmm *f, size_t n, const double *x, double rad, int ps, int pt, double theta, int p,
                         size_t leaf, double tol, uint64_t *s) {
  const int nv = 2;
  double *src = random_src(n * nv * NC(ps) + 1, s), *tgt = malloc((n * nv * NC(pt) + 1) * sizeof *tgt);
  assert_non_null(tgt);
  assert_int_equal(hf__fmm_plan(f, n, x, rad, ps, pt, p, theta, nv, leaf), HF_OK);
  check_near(f, n, x, rad, theta);
  assert_int_equal(hf__fmm_eval(f, src, tgt), HF_OK);
  double *ref = far_reference(f, n, x, ps, pt, nv, src);
  const double e = max_rel(n * nv * NC(pt), tgt, ref);
  if (!(e <= tol)) fail_msg("n %zu: error %.3g > %.3g", n, e, tol);
  free(ref);
  free(src);
  free(tgt);
}

/* An evaluation at a lower order on a plan of order p is the evaluation of a
 * plan of that order (the tree and lists do not depend on p): the same bits;
 * orders outside [max(ps, pt), p] are clamped; the error falls with the
 * order as theta^(q+1). */
static void test_fmm_eval_order(void **state) {
  (void)state;
  uint64_t s = 47;
  const size_t n = 240;
  const int ps = 3, pt = 4, nv = 4, p = 14;
  double *x = ball(n, 6.0 * cbrt((double)n) * 0.62, &s);
  double *src = random_src(n * nv * NC(ps), &s);
  const size_t nt = n * nv * NC(pt);
  double *lo = malloc(nt * sizeof *lo), *ref = malloc(nt * sizeof *ref), *full = malloc(nt * sizeof *full);
  assert_true(lo && ref && full);
  hf__fmm *f = fmm_new(), *g = fmm_new();
  assert_int_equal(hf__fmm_plan(f, n, x, 1.0, ps, pt, p, 0.5, nv, 8), HF_OK);
  assert_int_equal(hf__fmm_eval(f, src, full), HF_OK);
  double *exact = far_reference(f, n, x, ps, pt, nv, src), prev = INFINITY;
  for (int q = pt; q <= p; q += 2) {
    assert_int_equal(hf__fmm_plan(g, n, x, 1.0, ps, pt, q, 0.5, nv, 8), HF_OK);
    assert_int_equal(hf__fmm_eval(g, src, ref), HF_OK);
    assert_int_equal(hf__fmm_eval_order(f, src, lo, q), HF_OK);
    assert_memory_equal(lo, ref, nt * sizeof *lo);
    const double e = max_rel(nt, lo, exact);
    if (!(e < prev)) fail_msg("order %d: error %.3g not below %.3g", q, e, prev);
    prev = e;
  }
  assert_int_equal(hf__fmm_eval_order(f, src, lo, p + 5), HF_OK); /* above the plan: the plan's order */
  assert_memory_equal(lo, full, nt * sizeof *lo);
  assert_int_equal(hf__fmm_plan(g, n, x, 1.0, ps, pt, pt, 0.5, nv, 8), HF_OK);
  assert_int_equal(hf__fmm_eval(g, src, ref), HF_OK);
  assert_int_equal(hf__fmm_eval_order(f, src, lo, 0), HF_OK); /* below the points' orders: max(ps, pt) */
  assert_memory_equal(lo, ref, nt * sizeof *lo);
  free(exact);
  free(lo);
  free(ref);
  free(full);
  free(src);
  free(x);
  hf__fmm_destroy(f);
  hf__fmm_destroy(g);
}

/* The threaded evaluation (levels, far terms by target) gives the serial
 * one's bits on 2, 3 and 4 threads, set before or after the plan, at the
 * plan's order and a lower one; threads < 1 are refused. */
static void test_fmm_threads(void **state) {
  (void)state;
  uint64_t s = 53;
  const size_t n = 400;
  const int ps = 4, pt = 4, nv = 4;
  double *x = ball(n, 6.0 * cbrt((double)n) * 0.62, &s);
  double *src = random_src(n * nv * NC(ps), &s);
  const size_t nt = n * nv * NC(pt);
  double *one = malloc(nt * sizeof *one), *many = malloc(nt * sizeof *many);
  assert_true(one && many);
  for (int order = 14; order >= 8; order -= 6) {
    hf__fmm *f = fmm_new();
    assert_int_equal(hf__fmm_plan(f, n, x, 1.0, ps, pt, 14, 0.5, nv, 6), HF_OK);
    assert_int_equal(hf__fmm_eval_order(f, src, one, order), HF_OK);
    for (int th = 2; th <= 4; ++th) {
      hf__fmm *g = fmm_new();
      if (th == 3) { /* before the plan */
        assert_int_equal(hf__fmm_set_threads(g, th), HF_OK);
        assert_int_equal(hf__fmm_plan(g, n, x, 1.0, ps, pt, 14, 0.5, nv, 6), HF_OK);
      } else {
        assert_int_equal(hf__fmm_plan(g, n, x, 1.0, ps, pt, 14, 0.5, nv, 6), HF_OK);
        assert_int_equal(hf__fmm_set_threads(g, th), HF_OK);
      }
      assert_int_equal(hf__fmm_eval_order(g, src, many, order), HF_OK);
      assert_memory_equal(one, many, nt * sizeof *one);
      hf__fmm_destroy(g);
    }
    assert_int_equal(hf__fmm_set_threads(f, 0), HF_EINVAL);
    assert_int_equal(hf__fmm_set_threads(NULL, 2), HF_EINVAL);
    hf__fmm_destroy(f);
  }
  free(one);
  free(many);
  free(src);
  free(x);
}

static void test_fmm_degenerate(void **state) {
  (void)state;
  uint64_t s = 47;
  hf__fmm *f = fmm_new();
  const double tol = 20.0 * pow(0.5, 13);
  double x[3 * 300];
  /* n = 0, 1, 2 (near and far) */
  assert_int_equal(hf__fmm_plan(f, 0, NULL, 1.0, 2, 2, 4, 0.5, 1, 4), HF_OK);
  assert_int_equal(hf__fmm_near(f, NULL, NULL), 0);
  assert_int_equal(hf__fmm_eval(f, NULL, NULL), HF_OK);
  x[0] = 1.0, x[1] = 2.0, x[2] = 3.0;
  check_config(f, 1, x, 1.0, 3, 4, 0.5, 12, 4, 0.0, &s);
  assert_int_equal(hf__fmm_m2l_count(f), 0);
  x[3] = 1.0, x[4] = 2.0, x[5] = 6.0; /* 2 rad = 2 < 0.5 * 3: near */
  check_config(f, 2, x, 1.0, 3, 4, 0.5, 12, 4, 0.0, &s);
  assert_int_equal(hf__fmm_near(f, NULL, NULL), 1);
  x[5] = 8.0; /* 0.5 * 5 >= 2: far, exact point to point (leaf 1: two nodes) */
  check_config(f, 2, x, 1.0, 3, 4, 0.5, 12, 1, 1e-15, &s);
  assert_int_equal(hf__fmm_m2l_count(f), 2);
  check_config(f, 2, x, 1.0, 3, 4, 0.5, 12, 4, 0.0, &s); /* one leaf of two points: near */
  assert_int_equal(hf__fmm_near(f, NULL, NULL), 1);
  /* coincident points (rad 0: near only when coincident; only the value at
   * the point, order 0, is meaningful) and a tight clump */
  for (size_t i = 0; i < 40; ++i) {
    for (int k = 0; k < 3; ++k) x[3 * i + k] = (i < 20) ? 5.0 : 30.0 + 1e-9 * (double)(i % 3) * (k + 1);
  }
  for (size_t i = 40; i < 120; ++i) rand_in_ball(&s, 40.0, x + 3 * i);
  check_config(f, 120, x, 0.0, 0, 0, 0.5, 12, 4, tol, &s);
  check_config(f, 120, x, 1.0, 3, 4, 0.5, 12, 1, tol, &s);
  /* a line, a plane, two distant clusters */
  for (size_t i = 0; i < 300; ++i) {
    x[3 * i] = 6.0 * (double)i + 0.5 * t_rand(&s);
    x[3 * i + 1] = x[3 * i + 2] = 0.0;
  }
  check_config(f, 300, x, 1.0, 3, 4, 0.5, 12, 4, tol, &s);
  for (size_t i = 0; i < 300; ++i) {
    x[3 * i] = 100.0 * t_rand(&s);
    x[3 * i + 1] = 100.0 * t_rand(&s);
    x[3 * i + 2] = 7.0;
  }
  check_config(f, 300, x, 1.0, 3, 4, 0.6, 12, 8, 20.0 * pow(0.6, 13), &s);
  for (size_t i = 0; i < 300; ++i) {
    rand_in_ball(&s, 20.0, x + 3 * i);
    if (i % 2) x[3 * i] += 1e4;
  }
  check_config(f, 300, x, 1.0, 3, 4, 0.4, 10, 8, 20.0 * pow(0.4, 11), &s);
  hf__fmm_destroy(f);
}

static void expect_einval(int st, const hf__fmm *f, const char *word) {
  assert_int_equal(st, HF_EINVAL);
  if (!strstr(hf__fmm_message(f), word)) fail_msg("message '%s' does not mention '%s'", hf__fmm_message(f), word);
}

static void test_fmm_errors(void **state) {
  (void)state;
  hf__fmm *f = fmm_new();
  double x[6] = {0, 0, 0, 5, 0, 0}, src[64] = {0}, tgt[64];
  expect_einval(hf__fmm_eval(f, src, tgt), f, "no plan");
  expect_einval(hf__fmm_eval_order(f, src, tgt, 3), f, "no plan");
  expect_einval(hf__fmm_plan(f, 2, NULL, 1, 2, 2, 4, 0.5, 1, 4), f, "NULL");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 0.0, 1, 4), f, "theta");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 1.0, 1, 4), f, "theta");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, NAN, 1, 4), f, "theta");
  expect_einval(hf__fmm_plan(f, 2, x, 1, -1, 2, 4, 0.5, 1, 4), f, "negative");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 5, 4, 0.5, 1, 4), f, "order p");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, HF__LAP_PMAX + 1, 0.5, 1, 4), f, "order p");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 0.5, 0, 4), f, "nv");
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 0.5, 1, 0), f, "leaf");
  expect_einval(hf__fmm_plan(f, 2, x, -1, 2, 2, 4, 0.5, 1, 4), f, "rad");
  expect_einval(hf__fmm_plan(f, 2, x, INFINITY, 2, 2, 4, 0.5, 1, 4), f, "rad");
  x[4] = NAN;
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 0.5, 1, 4), f, "point 1");
  x[4] = 0.0;
  assert_int_equal(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 0.5, 1, 4), HF_OK);
  expect_einval(hf__fmm_eval(f, NULL, tgt), f, "NULL");
  expect_einval(hf__fmm_eval_order(f, src, NULL, 3), f, "NULL");
  assert_int_equal(hf__fmm_eval_order(NULL, src, tgt, 3), HF_EINVAL);
  assert_int_equal(hf__fmm_eval(f, src, tgt), HF_OK);
  /* a failed plan drops the previous one */
  expect_einval(hf__fmm_plan(f, 2, x, 1, 2, 2, 4, 0.5, 1, 0), f, "leaf");
  expect_einval(hf__fmm_eval(f, src, tgt), f, "no plan");
  assert_true(hf__fmm_bytes(f) > 0);
  assert_int_equal(hf__fmm_create(NULL), HF_EINVAL);
  hf__fmm_destroy(NULL);
  hf__fmm_destroy(f);
}

int main(void) {
  const struct CMUnitTest tests[] = {
    cmocka_unit_test(test_ncoef),     cmocka_unit_test(test_p2m_m2p), cmocka_unit_test(test_gradients_fd),
    cmocka_unit_test(test_m2l_l2p),   cmocka_unit_test(test_m2l_exact), cmocka_unit_test(test_m2l_rotation), cmocka_unit_test(test_m2m),
    cmocka_unit_test(test_l2l),       cmocka_unit_test(test_fmm_partition), cmocka_unit_test(test_fmm_accuracy),
    cmocka_unit_test(test_fmm_eval_order), cmocka_unit_test(test_fmm_threads), cmocka_unit_test(test_fmm_degenerate), cmocka_unit_test(test_fmm_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
