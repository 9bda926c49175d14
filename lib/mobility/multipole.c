/* The multipole mobility evaluator of order L with the lubrication correction.
 *
 * Without lubrication: the Galerkin multipole mobility M_L (lib/multipole).
 * With lubrication (Cichocki et al. 1994; superposition in friction space):
 *   Z = M_L^-1 + sum_pairs w(s) [Z2_exact(s) - Z2_L(s)],   M = Z^-1,
 * evaluated without forming M_L^-1 as (I + M_L Delta) M = M_L (docs/multipole.md,
 * "Lubrication"). Z2_exact comes from the exact Jeffrey–Onishi pair functions; Z2_L is
 * the same pair computed by the multipole code at the same L, tabulated once per
 * handle by a Chebyshev interpolant (in s up to s = 20.5, in 1/s beyond, where the
 * functions are series in 1/s; a table that does not reach its accuracy is an error). Cut-off: s_t is the distance past which every scalar
 * of the correction stays below the tolerance. The correction decays algebraically
 * (~s^-4 at L = 1), so s_t is searched outward on a geometric grid from s = 20 until
 * the correction has stayed below the tolerance over a factor FAR_QUIET in s, and
 * inward from s = 20 when it is already below there. Pairs beyond s_t + 0.5 are
 * skipped and the correction is tapered to zero by a C2 step over [s_t, s_t + 0.5]:
 * continuous in distance, changed only where it is below the tolerance anyway.
 * Units: internally a = 1, mu = 1. */
#include <cblas.h>
#include <lapacke.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "internal/jeffrey_onishi.h"
#include "internal/mobility_impl.h"
#include "internal/cells.h"
#include "internal/galerkin.h"
#include "internal/matfree.h"

#define TAPER_WIDTH 0.5
#define S_SCAN_MAX 20.0   /* inward scan start; the table is in s up to S_SCAN_MAX + TAPER_WIDTH */
#define S_FAR_RATIO 1.02  /* outward scan: geometric grid */
#define S_FAR_LIMIT 4000.0 /* a correction still above tol beyond this is refused */
#define FAR_QUIET 2.0     /* the correction must stay below tol over [s, FAR_QUIET s] */
#define CHEB_MAX 256
#define CHEB_GOAL 1e-12   /* table accuracy, relative to max(1, |value|) */
/* solver "auto": the dense path up to this many beads for an apply, and for
 * matrices up to this many Galerkin unknowns (1 022 beads at L = 3, the dense
 * core's limit), matrix-free above */
#define AUTO_DENSE_MAX 256
#define AUTO_DENSE_UNKNOWNS 46000

_Static_assert(HF_MULTIPOLE_MAX_ORDER <= HF__MP_LMAX, "public order limit exceeds the core's");

typedef struct mp_impl {
  hf__mp *mp;
  int L, lubrication;
  double tol;
  double s_taper, s_max; /* correction: full below s_taper, zero beyond s_max */
  double achieved;       /* largest correction scalar left out, or the table's error */
  int inverse;           /* table variable: 0 s, 1 1/s */
  int ncheb;
  double cheb[HF__JO_NFUNC][CHEB_MAX]; /* Z2_L scalars on [2, s_max] */
  /* work buffers, grown with n */
  size_t cap, xcap;
  double *xs, *M, *A, *b;
  lapack_int *ipiv;
  size_t pair_cap, npairs;
  size_t *pi, *pj;
  double *pdelta; /* 144 per close pair */
  hf__pairs near; /* cell-list search result */
  int solver;     /* HF__SOLVER_* */
  double solver_tol; /* the iterative path's tolerance (hf_mobility_set_solver_tolerance) */
  hf__mf *mf;     /* matrix-free engine, made on first use */
} mp_impl;

/* ---- Chebyshev table of the order-L pair scalars ---- */

/* The table's variable u (s or 1/s) at s, and its ends u(2), u(s_max). */
static double cheb_u(const mp_impl *p, double s) { return p->inverse ? 1.0 / s : s; }

static double cheb_x(const mp_impl *p, double s) {
  const double ua = cheb_u(p, 2.0), ub = cheb_u(p, p->s_max);
  return (2.0 * cheb_u(p, s) - (ua + ub)) / (ub - ua);
}

/* The s of table coordinate x in [-1, 1]. */
static double cheb_s(const mp_impl *p, double x) {
  const double ua = cheb_u(p, 2.0), ub = cheb_u(p, p->s_max);
  const double u = 0.5 * ((ub - ua) * x + (ua + ub));
  return p->inverse ? 1.0 / u : u;
}

static void cheb_eval(const mp_impl *p, double s, double out[HF__JO_NFUNC]) {
  const double x = cheb_x(p, s);
  for (int f = 0; f < HF__JO_NFUNC; f++) {
    double b1 = 0.0, b2 = 0.0;
    for (int k = p->ncheb - 1; k >= 1; k--) {
      const double b0 = 2.0 * x * b1 - b2 + p->cheb[f][k];
      b2 = b1;
      b1 = b0;
    }
    out[f] = x * b1 - b2 + p->cheb[f][0];
  }
}

/* Fit ncheb coefficients from values at the Chebyshev points of the first kind. */
static int cheb_fit(mp_impl *p, int n) {
  double *vals = malloc((size_t)n * HF__JO_NFUNC * sizeof *vals);
  if (vals == NULL) return HF_ENOMEM;
  for (int k = 0; k < n; k++) {
    const double x = cos(HF_PI * (k + 0.5) / n);
    const double s = cheb_s(p, x);
    int rc = hf__mp_pair_resistance(p->mp, s, vals + (size_t)k * HF__JO_NFUNC);
    if (rc != HF_OK) {
      free(vals);
      return rc;
    }
  }
  for (int f = 0; f < HF__JO_NFUNC; f++)
    for (int j = 0; j < n; j++) {
      double c = 0.0;
      for (int k = 0; k < n; k++) c += vals[(size_t)k * HF__JO_NFUNC + f] * cos(HF_PI * j * (k + 0.5) / n);
      p->cheb[f][j] = (j == 0 ? 1.0 : 2.0) * c / n;
    }
  p->ncheb = n;
  free(vals);
  return HF_OK;
}

/* Largest scalar of the correction exact - L at s (JO normalisation). */
static int correction_size(mp_impl *p, double s, double *size) {
  double ex[HF__JO_NFUNC], ml[HF__JO_NFUNC];
  int rc = hf__jo_resistance(s, ex);
  if (rc == HF_OK) rc = hf__mp_pair_resistance(p->mp, s, ml);
  if (rc != HF_OK) return rc;
  double m = 0.0;
  for (int f = 0; f < HF__JO_NFUNC; f++) m = fmax(m, fabs(ex[f] - ml[f]));
  *size = m;
  return HF_OK;
}

/* Outward scan from S_SCAN_MAX on a geometric grid. On return *s_last is the last
 * grid point where the correction exceeds tol (0 if none), *left the largest
 * correction seen past it (over a factor FAR_QUIET in s). HF_EINVAL when the
 * correction still exceeds tol beyond S_FAR_LIMIT: the tolerance cannot be met. */
static int scan_outward(mp_impl *p, double *s_last, double *left, hf__error *err) {
  double quiet_from = 0.0, worst_quiet = 0.0;
  *s_last = 0.0;
  for (double s = S_SCAN_MAX;; s *= S_FAR_RATIO) {
    double size;
    int rc = correction_size(p, s, &size);
    if (rc != HF_OK) return hf__fail(err, rc, "lubrication table at s = %g: %s", s, hf__mp_message(p->mp));
    if (size > p->tol) {
      if (s > S_FAR_LIMIT)
        return hf__fail(err, HF_EINVAL,
                        "lubrication tolerance %g cannot be met at multipole order %d: the correction is still "
                        "%.3g at s = %g radii (raise the tolerance or the order)",
                        p->tol, p->L, size, s);
      *s_last = s;
      quiet_from = worst_quiet = 0.0;
      continue;
    }
    if (quiet_from == 0.0) quiet_from = s;
    worst_quiet = fmax(worst_quiet, size);
    if (s >= FAR_QUIET * quiet_from) {
      *left = worst_quiet;
      return HF_OK;
    }
  }
}

/* Fit the table on [2, s_max], doubling the nodes until midpoints agree to CHEB_GOAL;
 * HF_ENUMERIC when cheb_max nodes do not reach it. *err_fit: the midpoint error. */
static int tabulate(mp_impl *p, int cheb_max, double *err_fit, hf__error *err) {
  double worst = INFINITY;
  for (int n = 32; n <= cheb_max; n *= 2) {
    int rc = cheb_fit(p, n);
    if (rc != HF_OK) return hf__fail(err, rc, "lubrication table: %s", hf__mp_message(p->mp));
    worst = 0.0;
    for (int k = 0; k < 7; k++) {
      const double s = cheb_s(p, -1.0 + 2.0 * (k + 0.37) / 7.0);
      double direct[HF__JO_NFUNC], fit[HF__JO_NFUNC];
      if ((rc = hf__mp_pair_resistance(p->mp, s, direct)) != HF_OK)
        return hf__fail(err, rc, "lubrication table at s = %g: %s", s, hf__mp_message(p->mp));
      cheb_eval(p, s, fit);
      for (int f = 0; f < HF__JO_NFUNC; f++) worst = fmax(worst, fabs(direct[f] - fit[f]) / fmax(1.0, fabs(direct[f])));
    }
    if (worst < CHEB_GOAL) {
      *err_fit = worst;
      return HF_OK;
    }
  }
  return hf__fail(err, HF_ENUMERIC,
                  "lubrication table (order %d, s in [2, %g]) did not converge: error %.3g with %d Chebyshev nodes "
                  "(goal %g)",
                  p->L, p->s_max, worst, cheb_max, CHEB_GOAL);
}

/* Choose the cut-off from the tolerance, then tabulate Z2_L on [2, s_max]. */
static int prepare_lubrication(mp_impl *p, int cheb_max, hf__error *err) {
  double s_last, left = 0.0;
  int rc = scan_outward(p, &s_last, &left, err);
  if (rc != HF_OK) return rc;
  double s_t = 2.0;
  if (s_last > 0.0) {
    s_t = s_last * S_FAR_RATIO; /* the first grid point of the quiet run */
  } else {
    /* below tol from S_SCAN_MAX on: scan inward, s_t is where it first exceeds tol */
    for (double s = S_SCAN_MAX; s > 2.0; s -= 0.05) {
      double size;
      if ((rc = correction_size(p, s, &size)) != HF_OK)
        return hf__fail(err, rc, "lubrication table at s = %g: %s", s, hf__mp_message(p->mp));
      if (size > p->tol) {
        s_t = fmin(s + 0.05, S_SCAN_MAX);
        break;
      }
      left = fmax(left, size);
    }
  }
  p->s_taper = s_t;
  p->s_max = s_t + TAPER_WIDTH;
  /* the table in s as in 0.1.1 within [2, 20.5]; in 1/s beyond, or if s does not converge */
  p->inverse = p->s_max > S_SCAN_MAX + TAPER_WIDTH;
  double err_fit = 0.0;
  rc = tabulate(p, cheb_max, &err_fit, err);
  if (rc == HF_ENUMERIC && !p->inverse) {
    p->inverse = 1;
    rc = tabulate(p, cheb_max, &err_fit, err);
  }
  if (rc != HF_OK) return rc;
  p->achieved = fmax(left, err_fit);
  if (p->achieved > p->tol)
    return hf__fail(err, HF_EINVAL,
                    "lubrication tolerance %g cannot be met at multipole order %d: the tabulated pair functions "
                    "are accurate to %.3g only",
                    p->tol, p->L, err_fit);
  return HF_OK;
}

/* C2 step weight of the correction at s. */
static double taper(const mp_impl *p, double s) {
  if (s <= p->s_taper) return 1.0;
  if (s >= p->s_max) return 0.0;
  const double x = (s - p->s_taper) / (p->s_max - p->s_taper);
  return 1.0 - x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}

/* ---- buffers ---- */

static int grow_positions(mp_impl *p, size_t n, hf__error *err) {
  if (n <= p->xcap) return HF_OK;
  double *xs = realloc(p->xs, 3 * n * sizeof *xs);
  if (!xs) return hf__fail(err, HF_ENOMEM, "multipole: cannot allocate positions for %zu beads", n);
  p->xs = xs;
  p->xcap = n;
  return HF_OK;
}

/* Dense-path buffers (6n square), grown on the dense path only. */
static int grow(mp_impl *p, size_t n, hf__error *err) {
  if (n <= p->cap) return HF_OK;
  const size_t N6 = 6 * n;
  double *M = realloc(p->M, N6 * N6 * sizeof *M);
  if (M) p->M = M;
  double *A = realloc(p->A, N6 * N6 * sizeof *A);
  if (A) p->A = A;
  double *b = realloc(p->b, N6 * N6 * sizeof *b);
  if (b) p->b = b;
  lapack_int *ipiv = realloc(p->ipiv, N6 * sizeof *ipiv);
  if (ipiv) p->ipiv = ipiv;
  if (!M || !A || !b || !ipiv)
    return hf__fail(err, HF_ENOMEM, "multipole: cannot allocate work space for %zu beads", n);
  p->cap = n;
  return HF_OK;
}

static int push_pair(mp_impl *p, size_t i, size_t j, hf__error *err) {
  if (p->npairs == p->pair_cap) {
    size_t cap = p->pair_cap ? 2 * p->pair_cap : 16;
    size_t *pi = realloc(p->pi, cap * sizeof *pi);
    if (pi) p->pi = pi;
    size_t *pj = realloc(p->pj, cap * sizeof *pj);
    if (pj) p->pj = pj;
    double *pd = realloc(p->pdelta, cap * 144 * sizeof *pd);
    if (pd) p->pdelta = pd;
    if (!pi || !pj || !pd) return hf__fail(err, HF_ENOMEM, "multipole: cannot allocate the pair list");
    p->pair_cap = cap;
  }
  p->pi[p->npairs] = i;
  p->pj[p->npairs] = j;
  p->npairs++;
  return HF_OK;
}

/* Scale positions to a = 1, reject overlaps, and (with lubrication) list the
 * close pairs with their 12x12 friction corrections. */
static int prepare(hf_mobility *m, mp_impl *p, size_t n, const double *x) {
  int rc = grow_positions(p, n, &m->err);
  if (rc != HF_OK) return rc;
  const double a = m->radius;
  for (size_t i = 0; i < 3 * n; i++) p->xs[i] = x[i] / a;
  p->npairs = 0;
  /* pairs closer than the lubrication cut-off (and every overlap) by cell list,
   * in (i, j) order as a double loop would find them */
  const double cut = fmax(p->lubrication ? p->s_max : 0.0, 2.5);
  if ((rc = hf__cell_pairs(n, p->xs, cut, &p->near)) != HF_OK)
    return hf__fail(&m->err, rc, "multipole: pair search failed for %zu beads", n);
  for (size_t k = 0; k < p->near.n; k++) {
    const size_t i = p->near.i[k], j = p->near.j[k];
    const double *xi = p->xs + 3 * i, *xj = p->xs + 3 * j;
    const double d[3] = {xj[0] - xi[0], xj[1] - xi[1], xj[2] - xi[2]};
    const double s = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
    if (!(s > 2.0))
      return hf__fail(&m->err, HF_EDOMAIN,
                      "beads %zu and %zu overlap or touch (centre distance %.17g radii): "
                      "the multipole method needs separate spheres",
                      i, j, s);
    if (!p->lubrication || s >= p->s_max) continue;
    if ((rc = push_pair(p, i, j, &m->err)) != HF_OK) return rc;
    double ex[HF__JO_NFUNC], ml[HF__JO_NFUNC], dl[HF__JO_NFUNC];
    rc = hf__jo_resistance(s, ex);
    if (rc != HF_OK) return hf__fail(&m->err, HF_EDOMAIN, "exact pair functions refused s = %.17g", s);
    cheb_eval(p, s, ml);
    const double w = taper(p, s);
    for (int f = 0; f < HF__JO_NFUNC; f++) dl[f] = w * (ex[f] - ml[f]);
    const double e[3] = {d[0] / s, d[1] / s, d[2] / s};
    hf__pair_friction_matrix(dl, e, p->pdelta + 144 * (p->npairs - 1));
  }
  return HF_OK;
}

static int mp_fail(hf_mobility *m, mp_impl *p, int rc) {
  return hf__fail(&m->err, rc, "multipole (L = %d): %s", p->L, hf__mp_message(p->mp));
}

/* Solve (I + M_L Delta) X = B for nrhs right-hand sides in B (overwritten with X),
 * with M_L in p->M and Delta the close pairs' 12x12 corrections: one LU, no inverse
 * (docs/multipole.md, "Method"). */
static int solve_corrected(hf_mobility *m, mp_impl *p, size_t n, double *B, size_t nrhs) {
  const size_t N6 = 6 * n;
  double *A = p->A, *M = p->M;
  memset(A, 0, N6 * N6 * sizeof *A);
  for (size_t k = 0; k < N6; k++) A[k * N6 + k] = 1.0;
  for (size_t q = 0; q < p->npairs; q++) {
    const size_t blk[2] = {6 * p->pi[q], 6 * p->pj[q]};
    const double *D = p->pdelta + 144 * q; /* 12x12 row-major, blocks (i, j) */
    for (int r = 0; r < 2; r++)   /* column block of M_L */
      for (int c = 0; c < 2; c++) /* A[:, blk[c]] += M[:, blk[r]] D[r][c] */
        cblas_dgemm(CblasRowMajor, CblasNoTrans, CblasNoTrans, (int)N6, 6, 6, 1.0, M + blk[r], (int)N6,
                    D + 72 * r + 6 * c, 12, 1.0, A + blk[c], (int)N6);
  }
  lapack_int info = LAPACKE_dgesv(LAPACK_ROW_MAJOR, (lapack_int)N6, (lapack_int)nrhs, A, (lapack_int)N6, p->ipiv,
                                  B, (lapack_int)nrhs);
  if (info != 0)
    return hf__fail(&m->err, info < 0 ? HF_ELAPACK : HF_ENUMERIC,
                    "multipole: lubrication-corrected system is singular (dgesv info %d)", (int)info);
  return HF_OK;
}

/* Corrected grand mobility into p->b (internal units), from p->M = M_L:
 * solve (I + M_L Delta) X = M_L. */
static int corrected_grand(hf_mobility *m, mp_impl *p, size_t n) {
  const size_t N6 = 6 * n;
  memcpy(p->b, p->M, N6 * N6 * sizeof *p->b);
  int rc = solve_corrected(m, p, n, p->b, N6);
  if (rc != HF_OK) return rc;
  /* the exact inverse is symmetric: remove the round-off asymmetry */
  for (size_t r = 0; r < N6; r++)
    for (size_t c = r + 1; c < N6; c++) {
      const double v = 0.5 * (p->b[r * N6 + c] + p->b[c * N6 + r]);
      p->b[r * N6 + c] = p->b[c * N6 + r] = v;
    }
  return HF_OK;
}

/* Which path serves n beads: for an apply, auto is dense up to
 * AUTO_DENSE_MAX beads; for a whole matrix (O(n^2) output anyway, 3n or 6n
 * iterative solves otherwise) auto stays dense while the dense matrix fits. */
static int iterative_for(const mp_impl *p, size_t n, int matrix) {
  if (p->solver != HF__SOLVER_AUTO) return p->solver == HF__SOLVER_ITERATIVE;
  if (matrix) return n * hf__mp_nunk(p->L) > AUTO_DENSE_UNKNOWNS;
  return n > AUTO_DENSE_MAX;
}

/* The matrix-free engine, made on first use, on the handle's thread count. */
static int engine(hf_mobility *m, mp_impl *p) {
  int rc = HF_OK;
  if (p->mf == NULL && (rc = hf__mf_create(&p->mf, p->L)) != HF_OK)
    return hf__fail(&m->err, rc, "multipole: cannot create the matrix-free solver");
  if (hf__mf_threads(p->mf) != m->threads && (rc = hf__mf_set_threads(p->mf, m->threads)) != HF_OK)
    return hf__fail(&m->err, rc, "multipole: %s", hf__mf_message(p->mf));
  /* one tolerance (docs/matrix-free.md): the Krylov residual a tenth of it,
   * the far field's product error five times it (HF__MF_FAR_PER_SOLVER) */
  if ((rc = hf__mf_set_tolerance(p->mf, 0.1 * p->solver_tol)) != HF_OK ||
      (rc = hf__mf_set_far(p->mf, HF__MF_FAR_AUTO, 0.0)) != HF_OK)
    return hf__fail(&m->err, rc, "multipole: %s", hf__mf_message(p->mf));
  return HF_OK;
}

/* Matrix-free velocities (internal units) for the prepared configuration. */
static int iterative_apply(hf_mobility *m, mp_impl *p, size_t n, const double *f, double *u) {
  int rc = engine(m, p);
  if (rc != HF_OK) return rc;
  rc = hf__mf_prepare(p->mf, n, p->xs, p->npairs, p->pi, p->pj, p->pdelta);
  if (rc == HF_OK) rc = hf__mf_apply(p->mf, f, u);
  if (rc != HF_OK) return hf__fail(&m->err, rc, "multipole (L = %d, iterative): %s", p->L, hf__mf_message(p->mf));
  return HF_OK;
}

static int multipole_apply(hf_mobility *m, void *impl, size_t n, const double *x, const double *f, double *u) {
  mp_impl *p = impl;
  int rc = prepare(m, p, n, x);
  if (rc != HF_OK) return rc;
  const double scale = 1.0 / (m->viscosity * m->radius);
  if (iterative_for(p, n, 0)) {
    if ((rc = iterative_apply(m, p, n, f, u)) != HF_OK) return rc;
    for (size_t i = 0; i < 3 * n; i++) u[i] *= scale;
    return HF_OK;
  }
  if (p->npairs == 0) { /* no close pair: no lubrication work at all */
    rc = hf__mp_apply(p->mp, n, p->xs, f, u);
    if (rc != HF_OK) return mp_fail(m, p, rc);
    for (size_t i = 0; i < 3 * n; i++) u[i] *= scale;
    return HF_OK;
  }
  if ((rc = grow(p, n, &m->err)) != HF_OK) return rc;
  const size_t N6 = 6 * n;
  rc = hf__mp_grand(p->mp, n, p->xs, p->M);
  if (rc != HF_OK) return mp_fail(m, p, rc);
  /* (I + M_L Delta) v = M_L (F, 0) */
  double *v = p->b;
  for (size_t k = 0; k < N6; k++) {
    double s = 0.0;
    const double *row = p->M + k * N6;
    for (size_t j = 0; j < n; j++) s += row[6 * j] * f[3 * j] + row[6 * j + 1] * f[3 * j + 1] + row[6 * j + 2] * f[3 * j + 2];
    v[k] = s;
  }
  if ((rc = solve_corrected(m, p, n, v, 1)) != HF_OK) return rc;
  for (size_t j = 0; j < n; j++)
    for (int a = 0; a < 3; a++) u[3 * j + a] = scale * v[6 * j + a];
  return HF_OK;
}

/* Grand mobility in internal units into p->b (corrected if lubrication applies). */
static int grand_internal(hf_mobility *m, mp_impl *p, size_t n, const double *x, const double **G) {
  int rc = prepare(m, p, n, x);
  if (rc != HF_OK) return rc;
  if ((rc = grow(p, n, &m->err)) != HF_OK) return rc;
  rc = hf__mp_grand(p->mp, n, p->xs, p->M);
  if (rc != HF_OK) return mp_fail(m, p, rc);
  if (p->npairs == 0) {
    *G = p->M;
    return HF_OK;
  }
  rc = corrected_grand(m, p, n);
  *G = p->b;
  return rc;
}

/* The 3n x 3n mobility (t6 = 0) or the 6n x 6n grand mobility (t6 = 1) by the
 * iterative path, column by column from unit forces (and torques), scaled to
 * physical units by sc (see multipole_grand); the configuration is prepared
 * once for all columns. */
static int iterative_columns(hf_mobility *m, mp_impl *p, size_t n, int t6, const double sc[2][2],
                             double *mat) {
  const size_t nc = t6 ? 6 : 3, N = nc * n;
  int rc = engine(m, p);
  if (rc != HF_OK) return rc;
  rc = hf__mf_prepare(p->mf, n, p->xs, p->npairs, p->pi, p->pj, p->pdelta);
  double *e = rc == HF_OK ? calloc(2 * N, sizeof *e) : NULL;
  if (rc == HF_OK && e == NULL) return hf__fail(&m->err, HF_ENOMEM, "multipole: out of memory for %zu beads", n);
  for (size_t c = 0; c < N && rc == HF_OK; c++) {
    e[c] = 1.0;
    rc = t6 ? hf__mf_apply_grand(p->mf, e, e + N) : hf__mf_apply(p->mf, e, e + N);
    e[c] = 0.0;
    for (size_t r = 0; r < N; r++) mat[r * N + c] = e[N + r] * sc[(r % nc) / 3][(c % nc) / 3];
  }
  free(e);
  if (rc != HF_OK) return hf__fail(&m->err, rc, "multipole (L = %d, iterative): %s", p->L, hf__mf_message(p->mf));
  return HF_OK;
}

static int multipole_grand(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  mp_impl *p = impl;
  const double mu = m->viscosity, a = m->radius;
  const size_t N6 = 6 * n;
  /* U ~ F/(mu a), U ~ T/(mu a^2), Omega ~ F/(mu a^2), Omega ~ T/(mu a^3) */
  const double sc[2][2] = {{1.0 / (mu * a), 1.0 / (mu * a * a)}, {1.0 / (mu * a * a), 1.0 / (mu * a * a * a)}};
  int rc;
  if (iterative_for(p, n, 1)) { /* columns from unit forces and torques */
    if ((rc = prepare(m, p, n, x)) != HF_OK) return rc;
    return iterative_columns(m, p, n, 1, sc, mat);
  }
  const double *G;
  if ((rc = grand_internal(m, p, n, x, &G)) != HF_OK) return rc;
  for (size_t r = 0; r < N6; r++)
    for (size_t c = 0; c < N6; c++) mat[r * N6 + c] = G[r * N6 + c] * sc[(r % 6) / 3][(c % 6) / 3];
  return HF_OK;
}

static int multipole_matrix(hf_mobility *m, void *impl, size_t n, const double *x, double *mat) {
  mp_impl *p = impl;
  const double scale = 1.0 / (m->viscosity * m->radius);
  int rc = prepare(m, p, n, x);
  if (rc != HF_OK) return rc;
  if (iterative_for(p, n, 1)) { /* columns from unit forces */
    const double sc[2][2] = {{scale, scale}, {scale, scale}}; /* only [0][0] is read for 3 x 3 blocks */
    return iterative_columns(m, p, n, 0, sc, mat);
  }
  if (p->npairs == 0) {
    rc = hf__mp_translational(p->mp, n, p->xs, mat);
    if (rc != HF_OK) return mp_fail(m, p, rc);
    for (size_t i = 0; i < 9 * n * n; i++) mat[i] *= scale;
    return HF_OK;
  }
  const double *G;
  if ((rc = grand_internal(m, p, n, x, &G)) != HF_OK) return rc;
  const size_t N6 = 6 * n, N3 = 3 * n;
  for (size_t i = 0; i < n; i++)
    for (size_t a = 0; a < 3; a++)
      for (size_t j = 0; j < n; j++)
        for (size_t b = 0; b < 3; b++) mat[(3 * i + a) * N3 + 3 * j + b] = scale * G[(6 * i + a) * N6 + 6 * j + b];
  return HF_OK;
}

static void multipole_destroy(void *impl) {
  mp_impl *p = impl;
  if (p == NULL) return;
  hf__mp_destroy(p->mp);
  free(p->xs);
  free(p->M);
  free(p->A);
  free(p->b);
  free(p->ipiv);
  free(p->pi);
  free(p->pj);
  free(p->pdelta);
  hf__pairs_free(&p->near);
  hf__mf_destroy(p->mf);
  free(p);
}

const hf_mobility_ops hf__multipole_ops = {HF_MOBILITY_OPS_VERSION, sizeof(hf_mobility_ops), "multipole",
                                           HF_MOBILITY_TRANSLATION_INVARIANT,
                                           multipole_apply, multipole_matrix, multipole_grand, NULL,
                                           multipole_destroy};

/* (Re)build the evaluator for order L, lubrication flag and tolerance. */
int hf__multipole_configure(hf_mobility *m, int L, int lubrication, double tol) {
  return hf__multipole_configure_nodes(m, L, lubrication, tol, CHEB_MAX);
}

/* Same, with the lubrication table limited to cheb_max Chebyshev nodes (tests). */
int hf__multipole_configure_nodes(hf_mobility *m, int L, int lubrication, double tol, int cheb_max) {
  if (cheb_max < 1 || cheb_max > CHEB_MAX)
    return hf__fail(&m->err, HF_EINVAL, "lubrication table: node limit must be in 1..%d (got %d)", CHEB_MAX, cheb_max);
  if (L < 1 || L > HF_MULTIPOLE_MAX_ORDER)
    return hf__fail(&m->err, HF_EINVAL, "multipole order must be in 1..%d (got %d)", HF_MULTIPOLE_MAX_ORDER, L);
  if (!(isfinite(tol) && tol > 0.0 && tol < 1.0))
    return hf__fail(&m->err, HF_EINVAL, "lubrication tolerance must be in (0, 1) (got %g)", tol);
  mp_impl *p = calloc(1, sizeof *p);
  if (p == NULL) return hf__fail(&m->err, HF_ENOMEM, "multipole: out of memory");
  int rc = hf__mp_create(&p->mp, L);
  if (rc != HF_OK) {
    free(p);
    return hf__fail(&m->err, rc, "multipole: cannot create the order-%d evaluator", L);
  }
  p->L = L;
  p->lubrication = lubrication;
  p->tol = tol;
  p->solver = m->impl ? ((const mp_impl *)m->impl)->solver : HF__SOLVER_AUTO;
  p->solver_tol = m->impl ? ((const mp_impl *)m->impl)->solver_tol : HF_MOBILITY_SOLVER_TOLERANCE;
  if (lubrication && (rc = prepare_lubrication(p, cheb_max, &m->err)) != HF_OK) {
    multipole_destroy(p);
    return rc;
  }
  if (m->impl) multipole_destroy(m->impl);
  m->impl = p;
  return HF_OK;
}

void hf__multipole_set_solver(hf_mobility *m, int solver) { ((mp_impl *)m->impl)->solver = solver; }
int hf__multipole_solver(const hf_mobility *m) { return ((const mp_impl *)m->impl)->solver; }
void hf__multipole_set_solver_tolerance(hf_mobility *m, double tol) { ((mp_impl *)m->impl)->solver_tol = tol; }
double hf__multipole_solver_tolerance(const hf_mobility *m) { return ((const mp_impl *)m->impl)->solver_tol; }
int hf__multipole_far_order(const hf_mobility *m) {
  const mp_impl *p = m->impl;
  return p->mf ? hf__mf_far_order(p->mf) : 0;
}
int hf__multipole_uses_iterative(const hf_mobility *m, size_t n) { return iterative_for(m->impl, n, 0); }
int hf__multipole_iterations(const hf_mobility *m) {
  const mp_impl *p = m->impl;
  return p->mf ? hf__mf_iterations(p->mf) : 0;
}
int hf__multipole_order(const hf_mobility *m) { return ((const mp_impl *)m->impl)->L; }
int hf__multipole_lubrication(const hf_mobility *m) { return ((const mp_impl *)m->impl)->lubrication; }
double hf__multipole_tolerance(const hf_mobility *m) { return ((const mp_impl *)m->impl)->tol; }
double hf__multipole_cutoff(const hf_mobility *m) {
  const mp_impl *p = m->impl;
  return p->lubrication ? p->s_max : 0.0;
}
double hf__multipole_achieved_tolerance(const hf_mobility *m) {
  const mp_impl *p = m->impl;
  return p->lubrication ? p->achieved : 0.0;
}
