/* Exact maps between the Galerkin unknowns of a sphere and the four Laplace
 * expansions of its velocity potentials (docs/galerkin-far.md):
 *   source  c -> multipoles of (phi_1, phi_2, phi_3, psi) about the centre,
 *   target  locals of (phi_1, phi_2, phi_3, psi) -> test integrals.
 * Both are fixed matrices on the unit sphere, computed once by a quadrature
 * (Gauss-Legendre in cos(theta) x uniform azimuth) that integrates the
 * polynomial integrands exactly, and stored without their structural zeros.
 * The centre enters only through psi, which is absolute:
 * psi_abs = psi_rel + C . phi (so that sums over spheres need no common
 * reference point). */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <cblas.h>

#include "hydrofiber/common.h"
#include "internal/galerkin.h"
#include "internal/galerkin_far.h"
#include "internal/laplace.h"

#define PI_ 3.14159265358979323846

/* Sparse rows (compressed): row r holds the entries val[ptr[r] .. ptr[r+1]). */
typedef struct {
  size_t rows, *ptr;
  unsigned *col;
  double *val;
} csr;

struct hf__gfar {
  int L, ps, pt;
  size_t nl, ncs, nct; /* unknowns, coefficients per source / target expansion */
  csr S;               /* 4 ncs x nl: c -> (phi_1..3, psi_rel) multipoles */
  csr Tphi, Tpsi;      /* nl x 3 nct, nl x nct: the phi_1..3 and psi' locals -> t, psi' = psi - C . phi */
};

static void csr_free(csr *a) {
  free(a->ptr);
  free(a->col);
  free(a->val);
}

/* Zero the entries |a| <= tol[k] of row k (by_row) or column k: the
 * quadrature's rounding in place of exact zeros. The tolerances come from the
 * size of each expansion's basis function on the sphere (build), because the
 * expansions' normalisation scales every coefficient by its own factor (e.g.
 * 1/(n+m)!), and whole rows may be structurally zero. */
static void drop_rounding(double *A, size_t rows, size_t cols, int by_row, const double *tol) {
  for (size_t r = 0; r < rows; ++r)
    for (size_t c = 0; c < cols; ++c)
      if (fabs(A[r * cols + c]) <= tol[by_row ? r : c]) A[r * cols + c] = 0.0;
}

/* Compress the nonzero entries of the columns c0 .. c0 + cols of a dense
 * row-major matrix (leading dimension ld). */
static int csr_from_dense(csr *a, const double *A, size_t rows, size_t ld, size_t c0, size_t cols) {
  size_t nnz = 0;
  for (size_t r = 0; r < rows; ++r)
    for (size_t c = c0; c < c0 + cols; ++c) nnz += A[r * ld + c] != 0.0;
  a->rows = rows;
  a->ptr = malloc(sizeof(size_t) * (rows + 1));
  a->col = malloc(sizeof(unsigned) * (nnz ? nnz : 1));
  a->val = malloc(sizeof(double) * (nnz ? nnz : 1));
  if (!a->ptr || !a->col || !a->val) return HF_ENOMEM;
  size_t k = 0;
  for (size_t r = 0; r < rows; ++r) {
    a->ptr[r] = k;
    for (size_t c = c0; c < c0 + cols; ++c)
      if (A[r * ld + c] != 0.0) {
        a->col[k] = (unsigned)(c - c0);
        a->val[k++] = A[r * ld + c];
      }
  }
  a->ptr[rows] = k;
  return HF_OK;
}

/* y[r] (+)= row r of a . x */
static void csr_apply(const csr *a, const double *x, double *y, int add) {
  for (size_t r = 0; r < a->rows; ++r) {
    double s = add ? y[r] : 0.0;
    for (size_t k = a->ptr[r]; k < a->ptr[r + 1]; ++k) s += a->val[k] * x[a->col[k]];
    y[r] = s;
  }
}

static void cross(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

/* The basis vectors b_k (k in hf__mp_idx order) at the point of the unit sphere
 * with polar angle theta (ct = cos, st = sin > 0) and azimuth ph, as B[3k + c]:
 * Yhat = Y e_r, Psihat = grad_s Y / sqrt(n(n+1)), Phihat = e_r x Psihat, and at
 * n = 1 the pair (g, h) = ((Yhat + sqrt2 Psihat), (sqrt2 Yhat - Psihat)) / sqrt3. */
static void basis_at(const hf__mp_legtab *lt, int L, double ct, double st, double ph, double *B) {
  enum { NP = (HF__MP_LMAX + 1) * (HF__MP_LMAX + 1) };
  double P[NP], dP[NP], mPs[NP];
  hf__mp_legendre(lt, ct, st, P, dP, mPs);
  const int s = lt->L + 1;
  const double cp = cos(ph), sp = sin(ph);
  const double er[3] = {st * cp, st * sp, ct}, et[3] = {ct * cp, ct * sp, -st}, ep[3] = {-sp, cp, 0.0};
  const double r3 = 1.0 / sqrt(3.0), r2 = sqrt(2.0);
  for (int n = 1; n <= L; ++n) {
    const double sN = 1.0 / sqrt(n * (n + 1.0));
    for (int m = -n; m <= n; ++m) {
      const int mu = abs(m);
      /* Y = P T(ph); grad_s Y = dP T e_theta + (P / sin) T'(ph) e_phi */
      const double T = m > 0 ? cos(m * ph) : m < 0 ? sin(mu * ph) : 1.0;
      const double Tp = m > 0 ? -sin(m * ph) : m < 0 ? cos(mu * ph) : 0.0; /* T' / mu */
      const double Y = P[n * s + mu], dth = dP[n * s + mu] * T, dph = mPs[n * s + mu] * Tp;
      double y[3], ps[3], pp[3];
      for (int c = 0; c < 3; ++c) {
        y[c] = Y * T * er[c];
        ps[c] = sN * (dth * et[c] + dph * ep[c]);
      }
      cross(er, ps, pp);
      double *b0 = B + 3 * hf__mp_idx(n, m, 0), *b1 = B + 3 * hf__mp_idx(n, m, 1), *b2 = B + 3 * hf__mp_idx(n, m, 2);
      for (int c = 0; c < 3; ++c) {
        b0[c] = n == 1 ? r3 * (y[c] + r2 * ps[c]) : y[c];
        b1[c] = n == 1 ? r3 * (r2 * y[c] - ps[c]) : ps[c];
        b2[c] = pp[c];
      }
    }
  }
}

/* Dense S (4 ncs x nl) and T (nl x 4 nct) by the quadrature of nth x nph
 * nodes, one ring of constant theta at a time (two products per ring), and
 * the rounding level of each row of S and each column of T. */
static int build(hf__gfar *g, double *S, double *T, double *tolS, double *tolT) {
  const int L = g->L, deg = L + 1 + (g->ps > g->pt ? g->ps : g->pt); /* integrand degree */
  const int nth = deg / 2 + 2, nph = deg + 2;
  const size_t nl = g->nl, ncs = g->ncs, nct = g->nct, np = (size_t)nph;
  double *x = malloc(sizeof(double) * (size_t)nth * 2), *w = x ? x + nth : NULL;
  double *B = malloc(sizeof(double) * 3 * nl);
  double *ms = malloc(sizeof(double) * np * ncs);     /* ring: w x multipole of a unit charge at each node */
  double *F = malloc(sizeof(double) * 4 * np * nl);   /* ring: f_1..3 and y . f of every unknown */
  double *Bw = malloc(sizeof(double) * 3 * np * nl);  /* ring: w x the test functions, (node, component) rows */
  double *U = malloc(sizeof(double) * 3 * np * 4 * nct); /* ring: velocity of every unit local coefficient */
  double *unit = calloc(nct, sizeof(double));
  hf__mp_legtab *lt = malloc(sizeof *lt);
  int st = (x && B && ms && F && Bw && U && unit && lt) ? HF_OK : HF_ENOMEM;
  if (st == HF_OK) {
    hf__mp_legtab_init(lt, L);
    hf__mp_gauss_legendre(nth, x, w);
    memset(S, 0, sizeof(double) * 4 * ncs * nl);
    memset(T, 0, sizeof(double) * 4 * nct * nl);
    memset(tolS, 0, sizeof(double) * 4 * ncs);
    memset(tolT, 0, sizeof(double) * 4 * nct);
    const double k8 = 1.0 / (8.0 * PI_);
    for (int a = 0; a < nth; ++a) {
      const double ct = x[a], sn = sqrt(1.0 - ct * ct), wq = w[a] * 2.0 * PI_ / nph;
      for (size_t b = 0; b < np; ++b) {
        const double ph = 2.0 * PI_ * ((double)b + 0.5) / nph, y[3] = {sn * cos(ph), sn * sin(ph), ct};
        basis_at(lt, L, ct, sn, ph, B);
        /* source: phi_k multipoles += w f_k(y) m(y), psi_rel += w (y . f) m(y) */
        double *m = ms + b * ncs;
        memset(m, 0, sizeof(double) * ncs);
        hf__lap_p2m(g->ps, wq, y, m);
        for (size_t e = 0; e < ncs; ++e) /* rounding of an entry ~ eps 4 pi max|f| max|m_e|, max|f| < 1.2 */
          for (int v = 0; v < 4; ++v) tolS[v * ncs + e] = fmax(tolS[v * ncs + e], 1e-13 * fabs(m[e]) / wq);
        for (size_t j = 0; j < nl; ++j) {
          const double *f = B + 3 * j;
          for (int v = 0; v < 3; ++v) F[(v * np + b) * nl + j] = f[v];
          F[(3 * np + b) * nl + j] = y[0] * f[0] + y[1] * f[1] + y[2] * f[2];
          for (int c = 0; c < 3; ++c) Bw[(3 * b + c) * nl + j] = wq * f[c];
        }
        /* target: u of phi_k = R_e is (R_e e_k - y_k grad R_e) / 8pi, of psi' = R_e grad R_e / 8pi */
        for (size_t e = 0; e < nct; ++e) {
          unit[e] = 1.0;
          double r = 0.0, gr[3] = {0.0, 0.0, 0.0};
          hf__lap_l2p(g->pt, unit, y, &r, gr);
          unit[e] = 0.0;
          const double big = fmax(fabs(r), fmax(fabs(gr[0]), fmax(fabs(gr[1]), fabs(gr[2])))) * 1e-13 * k8;
          for (int v = 0; v < 4; ++v) tolT[v * nct + e] = fmax(tolT[v * nct + e], big);
          for (int c = 0; c < 3; ++c) {
            double *u = U + (3 * b + (size_t)c) * 4 * nct;
            for (int k = 0; k < 3; ++k) u[k * nct + e] = k8 * ((c == k ? r : 0.0) - y[k] * gr[c]);
            u[3 * nct + e] = k8 * gr[c];
          }
        }
      }
      for (int v = 0; v < 4; ++v)
        cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, (int)ncs, (int)nl, nph, 1.0, ms, (int)ncs, F + v * np * nl, (int)nl,
                    1.0, S + v * ncs * nl, (int)nl);
      cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, (int)nl, (int)(4 * nct), 3 * nph, 1.0, Bw, (int)nl, U, (int)(4 * nct),
                  1.0, T, (int)(4 * nct));
    }
  }
  free(x);
  free(B);
  free(ms);
  free(F);
  free(Bw);
  free(U);
  free(unit);
  free(lt);
  return st;
}

int hf__gfar_create_orders(hf__gfar **out, int L, int ps, int pt) {
  if (!out) return HF_EINVAL;
  *out = NULL;
  if (L < 1 || L > HF__MP_LMAX || ps < 0 || ps > HF__LAP_PMAX || pt < 0 || pt > HF__LAP_PMAX) return HF_EINVAL;
  hf__gfar *g = calloc(1, sizeof *g);
  if (!g) return HF_ENOMEM;
  g->L = L;
  g->ps = ps;
  g->pt = pt;
  g->nl = hf__mp_nunk(L);
  g->ncs = hf__lap_ncoef(ps);
  g->nct = hf__lap_ncoef(pt);
  double *S = malloc(sizeof(double) * 4 * g->ncs * g->nl), *T = malloc(sizeof(double) * 4 * g->nct * g->nl);
  double *tolS = malloc(sizeof(double) * 4 * g->ncs), *tolT = malloc(sizeof(double) * 4 * g->nct);
  int st = (S && T && tolS && tolT) ? build(g, S, T, tolS, tolT) : HF_ENOMEM;
  const size_t nct = g->nct;
  if (st == HF_OK) { /* rows of S are the output coefficients, columns of T the input ones */
    drop_rounding(S, 4 * g->ncs, g->nl, 1, tolS);
    drop_rounding(T, g->nl, 4 * nct, 0, tolT);
    st = csr_from_dense(&g->S, S, 4 * g->ncs, g->nl, 0, g->nl);
  }
  if (st == HF_OK) st = csr_from_dense(&g->Tphi, T, g->nl, 4 * nct, 0, 3 * nct);
  if (st == HF_OK) st = csr_from_dense(&g->Tpsi, T, g->nl, 4 * nct, 3 * nct, nct);
  free(S);
  free(T);
  free(tolS);
  free(tolT);
  if (st != HF_OK) {
    hf__gfar_destroy(g);
    return st;
  }
  *out = g;
  return HF_OK;
}

int hf__gfar_create(hf__gfar **out, int L) { return hf__gfar_create_orders(out, L, L + 1, L + 1); }

void hf__gfar_destroy(hf__gfar *g) {
  if (!g) return;
  csr_free(&g->S);
  csr_free(&g->Tphi);
  csr_free(&g->Tpsi);
  free(g);
}

int hf__gfar_order(const hf__gfar *g) { return g->L; }
int hf__gfar_ps(const hf__gfar *g) { return g->ps; }
int hf__gfar_pt(const hf__gfar *g) { return g->pt; }

size_t hf__gfar_flops(const hf__gfar *g) {
  const size_t nnz = g->S.ptr[g->S.rows] + g->Tphi.ptr[g->Tphi.rows] + g->Tpsi.ptr[g->Tpsi.rows];
  return 2 * nnz + 6 * (g->ncs + g->nct);
}

void hf__gfar_source(const hf__gfar *g, const double *c, const double C[3], double *M) {
  csr_apply(&g->S, c, M, 0);
  const size_t n = g->ncs;
  double *psi = M + 3 * n; /* psi_abs = psi_rel + C . phi */
  for (size_t e = 0; e < n; ++e) psi[e] += C[0] * M[e] + C[1] * M[n + e] + C[2] * M[2 * n + e];
}

void hf__gfar_target(const hf__gfar *g, const double *Lc, const double C[3], double *t) {
  const size_t n = g->nct;
  double psi[(HF__LAP_PMAX + 1) * (HF__LAP_PMAX + 1)]; /* psi' = psi - C . phi: psi relative to C */
  for (size_t e = 0; e < n; ++e) psi[e] = Lc[3 * n + e] - (C[0] * Lc[e] + C[1] * Lc[n + e] + C[2] * Lc[2 * n + e]);
  csr_apply(&g->Tphi, Lc, t, 1);
  csr_apply(&g->Tpsi, psi, t, 1);
}
