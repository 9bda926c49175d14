/* Tests of the exact maps Galerkin unknowns <-> Laplace expansions
 * (lib/multipole/galerkin_far.c): target(m2l(source(c))) against the exact
 * pair blocks hf__mp_pair_block (both directions, near and far pairs, centres
 * far from the origin), the source multipoles against a direct surface
 * quadrature of the potentials, the target map against a direct quadrature of
 * the test integrals for arbitrary harmonic potentials, the minimality of the
 * orders (one order less fails), the symmetry of the far-field pair matrix,
 * the whole far field through the fast multipole method of laplace.c against
 * the dense sum, error paths. */
#include <stdlib.h>
#include <string.h>

#include "test_util.h"
#include "internal/galerkin.h"
#include "internal/galerkin_far.h"
#include "internal/laplace.h"

static hf__gfar *make(int L, int ps, int pt) {
  hf__gfar *g = NULL;
  assert_int_equal(hf__gfar_create_orders(&g, L, ps, pt), HF_OK);
  assert_non_null(g);
  return g;
}

static double maxabs(const double *a, size_t n) {
  double m = 0;
  for (size_t i = 0; i < n; ++i) m = fmax(m, fabs(a[i]));
  return m;
}

static double maxdiff(const double *a, const double *b, size_t n) {
  double m = 0;
  for (size_t i = 0; i < n; ++i) m = fmax(m, fabs(a[i] - b[i]));
  return m;
}

/* t = test integrals on the sphere at Ci of the velocity of the density c on
 * the sphere at Cj, through the four expansions */
static void far_apply(const hf__gfar *g, const double *c, const double Cj[3], const double Ci[3], double *t) {
  const int ps = hf__gfar_ps(g), pt = hf__gfar_pt(g);
  const size_t ns = hf__lap_ncoef(ps), nt = hf__lap_ncoef(pt), nl = hf__mp_nunk(hf__gfar_order(g));
  double *M = malloc(sizeof(double) * 4 * ns), *Lc = calloc(4 * nt, sizeof(double));
  assert_non_null(M);
  assert_non_null(Lc);
  hf__gfar_source(g, c, Cj, M);
  const double d[3] = {Ci[0] - Cj[0], Ci[1] - Cj[1], Ci[2] - Cj[2]};
  hf__lap_m2l(ps, pt, 4, M, d, Lc);
  memset(t, 0, sizeof(double) * nl);
  hf__gfar_target(g, Lc, Ci, t);
  free(M);
  free(Lc);
}

/* Largest relative error |far - G c| / |G c| over both directions of the pair
 * (Cj -> Ci and Ci -> Cj), Ci - Cj = dist e, random c. */
static double pair_error(const hf__gfar *g, hf__mp *mp, double dist, const double e[3], const double Cj[3], uint64_t *seed) {
  const size_t nl = hf__mp_nunk(hf__gfar_order(g));
  double *G = malloc(sizeof(double) * nl * nl), *c = malloc(sizeof(double) * nl), *ref = malloc(sizeof(double) * nl),
         *t = malloc(sizeof(double) * nl);
  assert_non_null(G);
  assert_non_null(c);
  assert_non_null(ref);
  assert_non_null(t);
  const double Ci[3] = {Cj[0] + dist * e[0], Cj[1] + dist * e[1], Cj[2] + dist * e[2]};
  double err = 0;
  for (int dir = 0; dir < 2; ++dir) {
    const double s = dir ? -1.0 : 1.0, es[3] = {s * e[0], s * e[1], s * e[2]};
    assert_int_equal(hf__mp_pair_block(mp, dist, es, G), HF_OK); /* tests on the sphere at +dist es */
    for (size_t k = 0; k < nl; ++k) c[k] = 2.0 * t_rand(seed) - 1.0;
    for (size_t r = 0; r < nl; ++r) {
      ref[r] = 0;
      for (size_t k = 0; k < nl; ++k) ref[r] += G[r * nl + k] * c[k];
    }
    if (dir == 0) far_apply(g, c, Cj, Ci, t);
    else far_apply(g, c, Ci, Cj, t);
    err = fmax(err, maxdiff(t, ref, nl) / maxabs(ref, nl));
  }
  free(G);
  free(c);
  free(ref);
  free(t);
  return err;
}

static const double dirs[3][3] = {{0.48, -0.6, 0.64}, {-0.36, 0.8, -0.48}, {0.0, 0.0, 1.0}};
static const double dists[4] = {2.5, 4.0, 10.0, 50.0};

/* worst relative error over the directions and distances at order L, centre Cj */
static void worst(const hf__gfar *g, hf__mp *mp, const double Cj[3], double err[4]) {
  uint64_t seed = 11;
  for (int k = 0; k < 4; ++k) {
    err[k] = 0;
    for (int d = 0; d < 3; ++d) err[k] = fmax(err[k], pair_error(g, mp, dists[k], dirs[d], Cj, &seed));
  }
}

/* the key property: the far chain is the exact pair block */
static void test_pair_exact(void **state) {
  (void)state;
  /* centres near the origin, at |C| = 99 and 9.9e3: the absolute psi costs ~|C| eps */
  const double near0[3] = {0.3, -0.2, 0.1}, far0[3] = {61.0, -52.0, 58.0}, far1[3] = {6100.0, -5200.0, 5800.0};
  print_message("relative error of target(m2l(source c)) vs pair block c, dist = 2.5 4 10 50\n");
  for (int L = 1; L <= 5; ++L) {
    hf__gfar *g = NULL;
    assert_int_equal(hf__gfar_create(&g, L), HF_OK);
    assert_int_equal(hf__gfar_ps(g), L + 1);
    assert_int_equal(hf__gfar_pt(g), L + 1);
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    double e0[4], e1[4], e2[4];
    worst(g, mp, near0, e0);
    worst(g, mp, far0, e1);
    worst(g, mp, far1, e2);
    print_message("L=%d |C|~0.4: %.1e %.1e %.1e %.1e  |C|~99: %.1e %.1e %.1e %.1e  |C|~1e4: %.1e %.1e %.1e %.1e\n", L, e0[0],
                  e0[1], e0[2], e0[3], e1[0], e1[1], e1[2], e1[3], e2[0], e2[1], e2[2], e2[3]);
    for (int k = 0; k < 4; ++k) {
      if (!(e0[k] < 1e-13)) fail_msg("L=%d dist=%g: error %.3e", L, dists[k], e0[k]);
      if (!(e1[k] < 1e-12)) fail_msg("L=%d dist=%g, centres at |C|~99: error %.3e", L, dists[k], e1[k]);
      if (!(e2[k] < 1e-11)) fail_msg("L=%d dist=%g, centres at |C|~1e4: error %.3e", L, dists[k], e2[k]);
    }
    hf__mp_destroy(mp);
    hf__gfar_destroy(g);
  }
}

/* high orders: the stored maps keep every entry the normalisation of the
 * expansions makes small (factors like 1/(n+m)!) */
static void test_pair_exact_high(void **state) {
  (void)state;
  const double C0[3] = {0.3, -0.2, 0.1};
  for (int L = 8; L <= 12; L += 4) {
    hf__gfar *g = NULL;
    assert_int_equal(hf__gfar_create(&g, L), HF_OK);
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    uint64_t seed = 3;
    for (int d = 0; d < 3; ++d)
      for (int k = 0; k < 2; ++k) {
        const double dist = k ? 10.0 : 2.5, e = pair_error(g, mp, dist, dirs[d], C0, &seed);
        if (!(e < 1e-13)) fail_msg("L=%d dist=%g: error %.3e", L, dist, e);
      }
    hf__mp_destroy(mp);
    hf__gfar_destroy(g);
  }
}

/* one order less in either map is not exact; more orders change nothing */
static void test_orders_minimal(void **state) {
  (void)state;
  const double C0[3] = {0.3, -0.2, 0.1};
  print_message("dist = 2.5 4 10 50: ps = L / pt = L\n");
  for (int L = 1; L <= 5; ++L) {
    hf__mp *mp = NULL;
    assert_int_equal(hf__mp_create(&mp, L), HF_OK);
    hf__gfar *gs = make(L, L, L + 1), *gt = make(L, L + 1, L), *gm = make(L, L + 2, L + 3);
    double es[4], et[4], em[4];
    worst(gs, mp, C0, es);
    worst(gt, mp, C0, et);
    worst(gm, mp, C0, em);
    print_message("L=%d ps=L: %.1e %.1e %.1e %.1e   pt=L: %.1e %.1e %.1e %.1e\n", L, es[0], es[1], es[2], es[3], et[0], et[1],
                  et[2], et[3]);
    for (int k = 0; k < 4; ++k) {
      const double lack = k == 0 ? 1e-3 : 1e-12; /* the exact orders' bound, below */
      if (!(es[k] > lack)) fail_msg("L=%d ps=L exact at dist %g (%.3e)", L, dists[k], es[k]);
      if (!(et[k] > lack)) fail_msg("L=%d pt=L exact at dist %g (%.3e)", L, dists[k], et[k]);
      if (!(em[k] < 1e-13)) fail_msg("L=%d higher orders: error %.3e", L, em[k]);
    }
    hf__gfar_destroy(gs);
    hf__gfar_destroy(gt);
    hf__gfar_destroy(gm);
    hf__mp_destroy(mp);
  }
}

/* ---- direct surface quadrature of the basis (independent of the module) ---- */
static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* b_k(er) for all k at a point of the unit sphere, B[3k + c]; the surface
 * gradient of Y from centred differences of the harmonic along two tangents
 * (error ~1e-10, enough for the 1e-8 checks below) */
static void basis_fd(const hf__mp_legtab *lt, int L, const double er[3], double *B) {
  enum { NH = (HF__MP_LMAX + 1) * (HF__MP_LMAX + 1) };
  double Y[NH], Yp[NH], Ym[NH];
  double t1[3], t2[3], a[3] = {0.3, 0.5, 0.8};
  cross(er, a, t1);
  double n1 = sqrt(t1[0] * t1[0] + t1[1] * t1[1] + t1[2] * t1[2]);
  for (int c = 0; c < 3; ++c) t1[c] /= n1;
  cross(er, t1, t2);
  hf__mp_ylm_real(lt, er, Y);
  const int nh = (L + 1) * (L + 1);
  double gs[3 * NH];
  memset(gs, 0, sizeof gs);
  const double h = 1e-5;
  for (int dir = 0; dir < 2; ++dir) {
    const double *t = dir ? t2 : t1;
    double up[3], um[3];
    for (int c = 0; c < 3; ++c) { /* great circle through er along t: exact tangent derivative */
      up[c] = cos(h) * er[c] + sin(h) * t[c];
      um[c] = cos(h) * er[c] - sin(h) * t[c];
    }
    hf__mp_ylm_real(lt, up, Yp);
    hf__mp_ylm_real(lt, um, Ym);
    for (int k = 0; k < nh; ++k)
      for (int c = 0; c < 3; ++c) gs[3 * k + c] += (Yp[k] - Ym[k]) / (2 * h) * t[c];
  }
  for (int n = 1; n <= L; ++n)
    for (int m = -n; m <= n; ++m) {
      const int k = n * n + n + m;
      const double sN = 1.0 / sqrt(n * (n + 1.0));
      double y[3], ps[3], ph[3];
      for (int c = 0; c < 3; ++c) {
        y[c] = Y[k] * er[c];
        ps[c] = sN * gs[3 * k + c];
      }
      cross(er, ps, ph);
      for (int c = 0; c < 3; ++c) {
        B[3 * hf__mp_idx(n, m, 0) + c] = n == 1 ? (y[c] + sqrt(2.0) * ps[c]) / sqrt(3.0) : y[c];
        B[3 * hf__mp_idx(n, m, 1) + c] = n == 1 ? (sqrt(2.0) * y[c] - ps[c]) / sqrt(3.0) : ps[c];
        B[3 * hf__mp_idx(n, m, 2) + c] = ph[c];
      }
    }
}

enum { NTH = 48, NPH = 96 };

/* phi_1..3 and psi (absolute) of the density c on the sphere at C, at x (outside) */
static void potentials_direct(int L, const double *c, const double C[3], const double x[3], double out[4]) {
  const size_t nl = hf__mp_nunk(L);
  hf__mp_legtab lt;
  hf__mp_legtab_init(&lt, L);
  double gx[NTH], gw[NTH], *B = malloc(sizeof(double) * 3 * nl);
  assert_non_null(B);
  hf__mp_gauss_legendre(NTH, gx, gw);
  out[0] = out[1] = out[2] = out[3] = 0;
  for (int a = 0; a < NTH; ++a)
    for (int b = 0; b < NPH; ++b) {
      const double st = sqrt(1 - gx[a] * gx[a]), ph = 2 * T_PI * b / NPH, w = gw[a] * 2 * T_PI / NPH;
      const double er[3] = {st * cos(ph), st * sin(ph), gx[a]}, y[3] = {C[0] + er[0], C[1] + er[1], C[2] + er[2]};
      basis_fd(&lt, L, er, B);
      double f[3] = {0, 0, 0};
      for (size_t k = 0; k < nl; ++k)
        for (int i = 0; i < 3; ++i) f[i] += c[k] * B[3 * k + i];
      const double r = sqrt((x[0] - y[0]) * (x[0] - y[0]) + (x[1] - y[1]) * (x[1] - y[1]) + (x[2] - y[2]) * (x[2] - y[2]));
      for (int i = 0; i < 3; ++i) out[i] += w * f[i] / r;
      out[3] += w * (y[0] * f[0] + y[1] * f[1] + y[2] * f[2]) / r;
    }
  free(B);
}

/* the source multipoles give the potentials of the density (absolute psi) */
static void test_source_direct(void **state) {
  (void)state;
  const double Cs[2][3] = {{0.3, -0.2, 0.1}, {40.0, 25.0, -30.0}};
  for (int L = 1; L <= 4; L += 3) {
    hf__gfar *g = NULL;
    assert_int_equal(hf__gfar_create(&g, L), HF_OK);
    const size_t nl = hf__mp_nunk(L), ns = hf__lap_ncoef(hf__gfar_ps(g));
    double *c = malloc(sizeof(double) * nl), *M = malloc(sizeof(double) * 4 * ns);
    assert_non_null(c);
    assert_non_null(M);
    uint64_t seed = 5;
    for (size_t k = 0; k < nl; ++k) c[k] = 2 * t_rand(&seed) - 1;
    for (int ic = 0; ic < 2; ++ic) {
      const double *C = Cs[ic];
      hf__gfar_source(g, c, C, M);
      const double rel[2][3] = {{1.2, 2.1, -1.9}, {0.0, 0.0, 1.5}};
      for (int p = 0; p < 2; ++p) {
        const double x[3] = {C[0] + rel[p][0], C[1] + rel[p][1], C[2] + rel[p][2]};
        double ref[4], v[4] = {0, 0, 0, 0};
        potentials_direct(L, c, C, x, ref);
        for (int k = 0; k < 4; ++k) hf__lap_m2p(hf__gfar_ps(g), M + k * ns, rel[p], v + k, NULL);
        const double scale = fmax(maxabs(ref, 3) * (1 + sqrt(C[0] * C[0] + C[1] * C[1] + C[2] * C[2])), fabs(ref[3]));
        for (int k = 0; k < 4; ++k)
          if (!(fabs(v[k] - ref[k]) < 1e-9 * scale)) fail_msg("L=%d potential %d: %.15g vs %.15g", L, k, v[k], ref[k]);
      }
    }
    free(c);
    free(M);
    hf__gfar_destroy(g);
  }
}

/* the target map integrates b . u exactly for arbitrary harmonic potentials:
 * point charges a_k / |x - z| (phi_k) and a_3 / |x - z| (psi) near the sphere */
static void test_target_direct(void **state) {
  (void)state;
  const double Cs[2][3] = {{0.3, -0.2, 0.1}, {-50.0, 35.0, 60.0}};
  const double zs[2][3] = {{2.2, 0.4, -0.3}, {-1.1, 1.7, 2.4}}; /* charge, relative to the centre */
  const double a[4] = {0.7, -1.3, 0.4, 0.9};
  for (int run = 0; run < 4; ++run) {
    const int L = run < 2 ? 1 : 4, lower = run % 2; /* lower: pt = L, not exact */
    hf__gfar *g = make(L, L + 1, lower ? L : L + 1);
    const int pt = hf__gfar_pt(g);
    const size_t nl = hf__mp_nunk(L), nt = hf__lap_ncoef(pt);
    double *Lc = malloc(sizeof(double) * 4 * nt), *t = malloc(sizeof(double) * nl), *ref = malloc(sizeof(double) * nl),
           *B = malloc(sizeof(double) * 3 * nl);
    assert_non_null(Lc);
    assert_non_null(t);
    assert_non_null(ref);
    assert_non_null(B);
    hf__mp_legtab lt;
    hf__mp_legtab_init(&lt, L);
    double gx[NTH], gw[NTH];
    hf__mp_gauss_legendre(NTH, gx, gw);
    for (int ic = 0; ic < 2; ++ic)
      for (int iz = 0; iz < 2; ++iz) {
        const double *C = Cs[ic], *zr = zs[iz], z[3] = {C[0] + zr[0], C[1] + zr[1], C[2] + zr[2]};
        /* local expansions about C of the four point potentials */
        memset(Lc, 0, sizeof(double) * 4 * nt);
        for (int k = 0; k < 4; ++k) {
          double M0[1] = {0}, o[3] = {0, 0, 0}, d[3] = {-zr[0], -zr[1], -zr[2]};
          hf__lap_p2m(0, a[k], o, M0);
          hf__lap_m2l(0, pt, 1, M0, d, Lc + k * nt);
        }
        memset(t, 0, sizeof(double) * nl);
        hf__gfar_target(g, Lc, C, t);
        memset(ref, 0, sizeof(double) * nl);
        for (int ia = 0; ia < NTH; ++ia)
          for (int ib = 0; ib < NPH; ++ib) {
            const double st = sqrt(1 - gx[ia] * gx[ia]), ph = 2 * T_PI * ib / NPH, w = gw[ia] * 2 * T_PI / NPH;
            const double er[3] = {st * cos(ph), st * sin(ph), gx[ia]}, x[3] = {C[0] + er[0], C[1] + er[1], C[2] + er[2]};
            const double r[3] = {x[0] - z[0], x[1] - z[1], x[2] - z[2]}, rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            /* u = (phi - x_j grad phi_j + grad psi) / 8pi, grad (1/|x - z|) = -r / rn^3 */
            double u[3];
            const double xa = x[0] * a[0] + x[1] * a[1] + x[2] * a[2];
            for (int i = 0; i < 3; ++i) u[i] = (a[i] / rn + (xa - a[3]) * r[i] / (rn * rn * rn)) / (8 * T_PI);
            basis_fd(&lt, L, er, B);
            for (size_t k = 0; k < nl; ++k) ref[k] += w * (B[3 * k] * u[0] + B[3 * k + 1] * u[1] + B[3 * k + 2] * u[2]);
          }
        const double e = maxdiff(t, ref, nl) / maxabs(ref, nl);
        if (!lower && !(e < 1e-8)) fail_msg("L=%d centre %d charge %d: target error %.3e", L, ic, iz, e);
        if (lower && !(e > 1e-4)) fail_msg("L=%d pt=L exact for centre %d charge %d (%.3e)", L, ic, iz, e);
      }
    free(Lc);
    free(t);
    free(ref);
    free(B);
    hf__gfar_destroy(g);
  }
}

/* the far-field pair matrices are each other's transposes (reciprocity) */
static void test_symmetry(void **state) {
  (void)state;
  const int L = 3;
  hf__gfar *g = NULL;
  assert_int_equal(hf__gfar_create(&g, L), HF_OK);
  const size_t nl = hf__mp_nunk(L);
  double *A = malloc(sizeof(double) * nl * nl), *B = malloc(sizeof(double) * nl * nl), *c = calloc(nl, sizeof(double)),
         *t = malloc(sizeof(double) * nl);
  assert_non_null(A);
  assert_non_null(B);
  assert_non_null(c);
  assert_non_null(t);
  const double Cj[3] = {1.0, 2.0, -0.5}, Ci[3] = {3.1, 0.4, 1.6};
  for (size_t k = 0; k < nl; ++k) {
    c[k] = 1.0;
    far_apply(g, c, Cj, Ci, t); /* column k of A = G_ij */
    for (size_t r = 0; r < nl; ++r) A[r * nl + k] = t[r];
    far_apply(g, c, Ci, Cj, t); /* column k of B = G_ji */
    for (size_t r = 0; r < nl; ++r) B[r * nl + k] = t[r];
    c[k] = 0.0;
  }
  double d = 0;
  for (size_t r = 0; r < nl; ++r)
    for (size_t k = 0; k < nl; ++k) d = fmax(d, fabs(A[r * nl + k] - B[k * nl + r]));
  if (!(d < 1e-13 * maxabs(A, nl * nl))) fail_msg("G_ij - G_ji^T: %.3e", d / maxabs(A, nl * nl));
  free(A);
  free(B);
  free(c);
  free(t);
  hf__gfar_destroy(g);
}

/* G = the exact pair block of spheres i and j of x (R_i - R_j along e). */
static void pair_block_of(hf__mp *mp, const double *x, size_t i, size_t j, double *G) {
  double e[3], r = 0;
  for (int q = 0; q < 3; ++q) r += (x[3 * i + q] - x[3 * j + q]) * (x[3 * i + q] - x[3 * j + q]);
  r = sqrt(r);
  for (int q = 0; q < 3; ++q) e[q] = (x[3 * i + q] - x[3 * j + q]) / r;
  assert_int_equal(hf__mp_pair_block(mp, r, e, G), HF_OK);
}

/* The whole far field: source maps, the fast multipole method of laplace.c,
 * target maps, plus the near pairs by exact pair blocks, against the dense sum
 * of all pair blocks; spheres at |C| ~ 200 (absolute psi through the tree).
 * Returns the relative error. */
static double chain_error(int L, size_t n, const double *x, const double *c, const double *ref, int p, double theta) {
  hf__gfar *g = NULL;
  hf__mp *mp = NULL;
  hf__fmm *f = NULL;
  assert_int_equal(hf__gfar_create(&g, L), HF_OK);
  assert_int_equal(hf__mp_create(&mp, L), HF_OK);
  assert_int_equal(hf__fmm_create(&f), HF_OK);
  const int ps = hf__gfar_ps(g), pt = hf__gfar_pt(g);
  const size_t nl = hf__mp_nunk(L), ns = 4 * hf__lap_ncoef(ps), nt = 4 * hf__lap_ncoef(pt);
  assert_int_equal(hf__fmm_plan(f, n, x, 1.0, ps, pt, p, theta, 4, 4), HF_OK);
  double *src = malloc(sizeof(double) * n * ns), *tgt = malloc(sizeof(double) * n * nt), *t = calloc(n * nl, sizeof(double)),
         *G = malloc(sizeof(double) * nl * nl);
  assert_non_null(src);
  assert_non_null(tgt);
  assert_non_null(t);
  assert_non_null(G);
  for (size_t i = 0; i < n; ++i) hf__gfar_source(g, c + i * nl, x + 3 * i, src + i * ns);
  assert_int_equal(hf__fmm_eval(f, src, tgt), HF_OK);
  for (size_t i = 0; i < n; ++i) hf__gfar_target(g, tgt + i * nt, x + 3 * i, t + i * nl);
  const size_t *pi, *pj;
  const size_t nn = hf__fmm_near(f, &pi, &pj);
  for (size_t k = 0; k < nn; ++k) { /* G_ji = G_ij^T */
    const size_t i = pi[k], j = pj[k];
    pair_block_of(mp, x, i, j, G);
    for (size_t a = 0; a < nl; ++a)
      for (size_t b = 0; b < nl; ++b) {
        t[i * nl + a] += G[a * nl + b] * c[j * nl + b];
        t[j * nl + b] += G[a * nl + b] * c[i * nl + a];
      }
  }
  const double err = maxdiff(t, ref, n * nl) / maxabs(ref, n * nl);
  free(src);
  free(tgt);
  free(t);
  free(G);
  hf__fmm_destroy(f);
  hf__mp_destroy(mp);
  hf__gfar_destroy(g);
  return err;
}

static void test_fmm_chain(void **state) {
  (void)state;
  const int L = 3;
  enum { N = 40 };
  const size_t nl = hf__mp_nunk(L);
  double x[3 * N];
  uint64_t s = 9;
  for (size_t i = 0; i < N;) { /* non-overlapping spheres (gaps >= 0.2) in a box of side 26 */
    const double p[3] = {26 * t_rand(&s) + 200, 26 * t_rand(&s) - 100, 26 * t_rand(&s)};
    int ok = 1;
    for (size_t j = 0; j < i; ++j) {
      const double d[3] = {p[0] - x[3 * j], p[1] - x[3 * j + 1], p[2] - x[3 * j + 2]};
      if (d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < 2.2 * 2.2) ok = 0;
    }
    if (ok) memcpy(x + 3 * i++, p, sizeof p);
  }
  double *c = malloc(sizeof(double) * N * nl), *ref = calloc(N * nl, sizeof(double)), *G = malloc(sizeof(double) * nl * nl);
  assert_non_null(c);
  assert_non_null(ref);
  assert_non_null(G);
  for (size_t i = 0; i < N * nl; ++i) c[i] = 2 * t_rand(&s) - 1;
  hf__mp *mp = NULL;
  assert_int_equal(hf__mp_create(&mp, L), HF_OK);
  for (size_t i = 0; i < N; ++i) /* the dense product, every ordered pair */
    for (size_t j = 0; j < N; ++j) {
      if (i == j) continue;
      pair_block_of(mp, x, i, j, G);
      for (size_t a = 0; a < nl; ++a)
        for (size_t b = 0; b < nl; ++b) ref[i * nl + a] += G[a * nl + b] * c[j * nl + b];
    }
  const double e8 = chain_error(L, N, x, c, ref, 8, 0.5), e16 = chain_error(L, N, x, c, ref, 16, 0.5),
               e16t = chain_error(L, N, x, c, ref, 16, 0.3);
  print_message("fmm chain, theta 0.5: p = 8 %.1e, p = 16 %.1e; theta 0.3, p = 16: %.1e\n", e8, e16, e16t);
  if (!(e16 < 1e-2 * e8 && e8 < 1e-3)) fail_msg("no convergence in p: %.3e, %.3e", e8, e16);
  if (!(e16t < 1e-10)) fail_msg("theta 0.3, p 16: %.3e", e16t);
  free(c);
  free(ref);
  free(G);
  hf__mp_destroy(mp);
}

static void test_errors(void **state) {
  (void)state;
  hf__gfar *g = (hf__gfar *)&g;
  assert_int_equal(hf__gfar_create(NULL, 3), HF_EINVAL);
  assert_int_equal(hf__gfar_create(&g, 0), HF_EINVAL);
  assert_null(g);
  assert_int_equal(hf__gfar_create(&g, HF__MP_LMAX + 1), HF_EINVAL);
  assert_null(g);
  assert_int_equal(hf__gfar_create_orders(&g, 2, -1, 5), HF_EINVAL);
  assert_int_equal(hf__gfar_create_orders(&g, 2, 3, HF__LAP_PMAX + 1), HF_EINVAL);
  assert_null(g);
  hf__gfar_destroy(NULL);
  assert_int_equal(hf__gfar_create(&g, 2), HF_OK);
  assert_int_equal(hf__gfar_order(g), 2);
  hf__gfar_destroy(g);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_pair_exact),    cmocka_unit_test(test_pair_exact_high), cmocka_unit_test(test_orders_minimal),
      cmocka_unit_test(test_source_direct), cmocka_unit_test(test_target_direct),   cmocka_unit_test(test_symmetry),
      cmocka_unit_test(test_fmm_chain),     cmocka_unit_test(test_errors),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
