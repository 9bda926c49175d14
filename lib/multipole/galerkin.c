/* Galerkin multipole mobility of N equal spheres (a = 1, mu = 1): handle,
 * assembly of the symmetric positive definite Galerkin matrix G (force-density
 * VSH unknowns, h = force/torque-free directions first, g = force and torque
 * directions last; lower triangle only), and the Schur complement
 * S = G_gg - G_gh G_hh^-1 G_hg, the grand mobility up to a diagonal scaling
 * (docs/multipole-core.md), read off the Cholesky factor of G. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>
#include "galerkin_impl.h"

#define PI_ 3.14159265358979323846


/* U = dF * (S g)_F with g_F = dF F; Omega = dT (S g)_T with g_T = dT T.
 * dF = 1/(sqrt3 c), dT = -1/(sqrt2 c), c = sqrt(4 pi / 3). */
static const double DF_ = 0.28209479177387814347; /* 1/sqrt(4 pi) */
static const double DT_ = -0.34549414947133547927; /* -sqrt(3/(8 pi)) */

static int fail(hf__mp *mp, int status, const char *what) {
  snprintf(mp->msg, sizeof mp->msg, "%s", what);
  return status;
}

int hf__mp_order(const hf__mp *mp) { return mp ? mp->L : 0; }
const char *hf__mp_message(const hf__mp *mp) { return mp ? mp->msg : "no multipole handle"; }

void hf__mp_destroy(hf__mp *mp) {
  if (!mp) return;
  for (int k = 0; k < HF__MP_NSET; ++k) {
    free(mp->qx[k]); free(mp->qy[k]); free(mp->qw[k]); free(mp->test[k]);
  }
  free(mp->src); free(mp->leg);
  free(mp->cache_K); free(mp->kpoly); free(mp->kpow); free(mp->kbuf); free(mp->wu); free(mp->wyi); free(mp->wr); free(mp->D); free(mp->Z);
  free(mp->P); free(mp->kind); free(mp->sub); free(mp->A); free(mp->vec); free(mp->S);
  free(mp);
}

int hf__mp_create(hf__mp **out, int L) { return hf__mp_create_nq(out, L, 0); }

int hf__mp_create_nq(hf__mp **out, int L, int nqo) {
  if (!out) return HF_EINVAL;
  *out = NULL;
  if (L < 1 || L > HF__MP_LMAX) return HF_EINVAL;
  hf__mp *mp = calloc(1, sizeof *mp);
  if (!mp) return HF_ENOMEM;
  mp->L = L;
  mp->NL = hf__mp_nunk(L);
  const size_t NL = mp->NL, s2 = (size_t)(L + 1) * (L + 1);
  /* quadrature nodes of the coaxial blocks (used to fit their polynomial form,
   * or directly in test mode): <= 1e-15 relative to a 200-node reference down to
   * contact for L = 1..16 (the error decays like D^(-1.6 (nq - L))) */
  mp->nq[0] = L + 30 + L / 2;
  if (nqo > 0) mp->nq[0] = nqo;
  mp->koff[0] = 0;
  for (int m = 0; m <= L; ++m) {
    mp->kdim[m] = 3 * (L - (m > 1 ? m : 1) + 1);
    mp->koff[m + 1] = mp->koff[m] + (size_t)mp->kdim[m] * mp->kdim[m];
  }
  for (int k = 0; k < HF__MP_NSET; ++k) {
    mp->toff[k][0] = 0;
    for (int m = 0; m <= L; ++m) mp->toff[k][m + 1] = mp->toff[k][m] + (size_t)3 * mp->nq[k] * mp->kdim[m];
  }
  int bad = 0;
  for (int k = 0; k < HF__MP_NSET; ++k) {
    mp->qx[k] = malloc(sizeof(double) * mp->nq[k]);
    mp->qy[k] = malloc(sizeof(double) * mp->nq[k]);
    mp->qw[k] = malloc(sizeof(double) * mp->nq[k]);
    mp->test[k] = malloc(sizeof(double) * mp->toff[k][L + 1]);
    bad |= !mp->qx[k] || !mp->qy[k] || !mp->qw[k] || !mp->test[k];
  }
  mp->src = malloc(sizeof(double) * mp->toff[0][L + 1]);
  mp->leg = malloc(sizeof(double) * (3 * s2 + 8) * mp->nq[0]);
  mp->cache_K = malloc(sizeof(double) * HF__MP_NCACHE * mp->koff[L + 1]);
  mp->kpoly = malloc(sizeof(double) * 4 * mp->koff[L + 1]);
  mp->kbuf = malloc(sizeof(double) * mp->koff[L + 1]);
  mp->kpow = malloc(mp->koff[L + 1]);
  mp->wu = malloc(sizeof(double) * 3 * L * (L + 2));
  mp->wyi = malloc(sizeof(double) * hf__mp_wigner_size(L));
  mp->wr = malloc(sizeof(double) * (2 * L + 1) * (2 * L + 1 + s2));
  mp->D = malloc(sizeof(double) * hf__mp_wigner_size(L));
  mp->Z = malloc(sizeof(double) * NL * NL);
  mp->P = malloc(sizeof(double) * NL * NL);
  mp->kind = malloc(sizeof(int) * NL);
  mp->sub = malloc(sizeof(int) * NL);
  if (bad || !mp->src || !mp->kpoly || !mp->kpow || !mp->kbuf || !mp->leg || !mp->cache_K || !mp->wu ||
      !mp->wyi || !mp->wr || !mp->D || !mp->Z || !mp->P || !mp->kind || !mp->sub) {
    hf__mp_destroy(mp);
    return HF_ENOMEM;
  }
  hf__mp_legtab_init(&mp->lt, L);
  for (int k = 0; k < HF__MP_NSET; ++k) {
    hf__mp_gauss_legendre(mp->nq[k], mp->qx[k], mp->qw[k]);
    for (int i = 0; i < mp->nq[k]; ++i) mp->qy[k][i] = sqrt((1.0 - mp->qx[k][i]) * (1.0 + mp->qx[k][i]));
  }
  for (int n = 1; n <= L; ++n) {
    hf__mp_chat(n, mp->Chat[n]);
    hf__mp_self_block(n, mp->self[n]);
  }
  for (int k = 0; k < HF__MP_NSET; ++k) hf__mp_init_tables(mp, k);
  for (int c = 0; c < HF__MP_NCACHE; ++c) mp->cache_m[c] = -1;
  if (nqo <= 0) { /* default: exact polynomial form of the coaxial blocks */
    int st = hf__mp_fit_coax(mp);
    if (st) {
      hf__mp_destroy(mp);
      return st;
    }
    mp->poly = 1;
  }
  if (hf__mp_init_wigner(mp)) {
    hf__mp_destroy(mp);
    return HF_ENUMERIC;
  }
  /* index map: n = 1 family 0 -> force, family 2 -> torque (m = 1, -1, 0 -> x, y, z) */
  {
    for (int n = 1; n <= L; ++n)
      for (int m = -n; m <= n; ++m)
        for (int f = 0; f < 3; ++f) {
          size_t i = hf__mp_idx(n, m, f);
          if (n == 1 && f != 1) {
            mp->kind[i] = f == 0 ? 1 : 2;
            mp->sub[i] = m == 1 ? 0 : (m == -1 ? 1 : 2);
          } else { /* h numbers follow the column order of the raw pair blocks */
            mp->kind[i] = 0;
            mp->sub[i] = (int)hf__mp_cidx(n, m, f) - (n == 1 ? 3 : 6);
          }
        }
  }
  snprintf(mp->msg, sizeof mp->msg, "no error");
  *out = mp;
  return HF_OK;
}

static int reserve(hf__mp *mp, size_t n) {
  if (n <= mp->cap_n) return HF_OK;
  if (n > (size_t)46000 / mp->NL) /* BLAS/LAPACK take int dimensions; n^2 NL^2 doubles */
    return fail(mp, HF_ENOMEM, "too many spheres for the dense Galerkin matrix");
  const size_t nt = n * mp->NL;
  double *A = realloc(mp->A, sizeof(double) * nt * nt);
  if (!A) return fail(mp, HF_ENOMEM, "out of memory for the Galerkin matrix");
  mp->A = A;
  double *v = realloc(mp->vec, sizeof(double) * 2 * nt);
  if (!v) return fail(mp, HF_ENOMEM, "out of memory for the Galerkin matrix");
  mp->vec = v;
  double *S = realloc(mp->S, sizeof(double) * 2 * 36 * n * n);
  if (!S) return fail(mp, HF_ENOMEM, "out of memory for the Schur complement");
  mp->S = S;
  mp->cap_n = n;
  return HF_OK;
}

static inline size_t gpos(const hf__mp *mp, size_t n, size_t i, size_t k) {
  const size_t nh = n * (mp->NL - 6);
  switch (mp->kind[k]) {
  case 0: return i * (mp->NL - 6) + (size_t)mp->sub[k];
  case 1: return nh + 3 * i + (size_t)mp->sub[k];
  default: return nh + 3 * n + 3 * i + (size_t)mp->sub[k];
  }
}

/* Validate the configuration and assemble G into mp->A (full, column-major). */
static int assemble(hf__mp *mp, size_t n, const double *x) {
  const size_t NL = mp->NL, nt = n * NL;
  for (size_t i = 0; i < 3 * n; ++i)
    if (!isfinite(x[i])) {
      /* the coordinates are in radii here: a finite input near DBL_MAX overflows */
      snprintf(mp->msg, sizeof mp->msg,
               "coordinate %zu of sphere %zu (from 0) is %g in units of the radius: a coordinate that large "
               "cannot be resolved (or it was NaN/inf)", i % 3 + 1, i / 3, x[i]);
      return HF_EINVAL;
    }
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      if (!(r >= 2.0)) {
        snprintf(mp->msg, sizeof mp->msg, "spheres %zu and %zu overlap (centre distance %.17g < 2 radii)", i, j, r);
        return HF_EDOMAIN;
      }
      if (!isfinite(r)) {
        snprintf(mp->msg, sizeof mp->msg, "distance of spheres %zu and %zu overflows", i, j);
        return HF_EDOMAIN;
      }
    }
  int st = reserve(mp, n);
  if (st) return st;
  double *A = mp->A;
  const size_t H = NL - 6; /* h unknowns per sphere, contiguous in A */
  /* zero the diagonal blocks (all h rows of sphere i plus its 9 degree-1 rows) */
  for (size_t i = 0; i < n; ++i) {
    size_t p9[9];
    for (size_t k = 0; k < 9; ++k) p9[k] = gpos(mp, n, i, k);
    for (size_t c = 0; c < NL; ++c) {
      double *col = A + (c < 9 ? p9[c] : i * H + c - 6) * nt;
      memset(col + i * H, 0, sizeof(double) * H);
      for (size_t k = 0; k < 9; ++k) col[p9[k]] = 0.0;
    }
    for (int l = 1; l <= mp->L; ++l)
      for (int m = -l; m <= l; ++m)
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b)
            A[gpos(mp, n, i, hf__mp_idx(l, m, a)) + gpos(mp, n, i, hf__mp_idx(l, m, b)) * nt] = mp->self[l][3 * a + b];
  }
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j) {
      double d[3] = {x[3 * i] - x[3 * j], x[3 * i + 1] - x[3 * j + 1], x[3 * i + 2] - x[3 * j + 2]};
      double r = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      double e[3] = {d[0] / r, d[1] / r, d[2] / r};
      hf__mp_pair_block_raw(mp, r, e, mp->P);
      /* rows of G: unknowns of i (hf__mp_idx order); columns: unknowns of j in
       * hf__mp_cidx order, whose entries 9.. are the h unknowns 3.. of j */
      size_t cj[9];
      for (int f = 0; f < 3; ++f)
        for (int m = -1; m <= 1; ++m) cj[hf__mp_cidx(1, m, f)] = gpos(mp, n, j, hf__mp_idx(1, m, f));
      const double *G = mp->P;
      const size_t hj = j * H;
      /* Only the lower triangle is used: block (j, i) = G^T (column pos_i(a) gets
       * row a of G); of block (i, j) only the 6 force/torque rows of i lie below
       * the diagonal (the h rows of i precede all columns of j). */
      for (size_t a = 0; a < NL; ++a) {
        const double *g = G + a * NL;
        const size_t pa = gpos(mp, n, i, a);
        double *col = A + pa * nt;
        memcpy(col + hj + 3, g + 9, sizeof(double) * (NL - 9));
        for (size_t b = 0; b < 9; ++b) col[cj[b]] = g[b];
        if (mp->kind[a] != 0) {
          double *row = A + pa;
          for (size_t b = 0; b < 9; ++b) row[cj[b] * nt] = g[b];
          for (size_t b = 9; b < NL; ++b) row[(hj + b - 6) * nt] = g[b];
        }
      }
    }
  return HF_OK;
}

/* Cholesky of the leading k x k block of G (lower triangle). */
static int factor(hf__mp *mp, size_t n, size_t k) {
  const size_t nt = n * mp->NL, nh = n * (mp->NL - 6);
  lapack_int info = LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'L', (lapack_int)k, mp->A, (lapack_int)nt);
  if (info < 0) return fail(mp, HF_ELAPACK, "dpotrf: invalid argument");
  if (info > 0) {
    snprintf(mp->msg, sizeof mp->msg, "Galerkin matrix not positive definite (dpotrf pivot %d of %zu, %zu h unknowns)",
             (int)info, k, nh);
    return HF_ENUMERIC;
  }
  return HF_OK;
}

/* After factor(n, nh + ng): the trailing ng x ng factor L22 satisfies
 * L22 L22^T = S (Schur complement onto the first ng g-directions). S (lower
 * triangle, ng x ng column-major) goes to mp->S. */
static void schur(hf__mp *mp, size_t n, size_t ng) {
  const size_t nt = n * mp->NL, nh = n * (mp->NL - 6);
  const double *L22 = mp->A + nh + nh * nt;
  double *T = mp->S + ng * ng;
  for (size_t c = 0; c < ng; ++c)
    for (size_t r = 0; r < ng; ++r) T[r + c * ng] = r >= c ? L22[r + c * nt] : 0.0;
  cblas_dsyrk(CblasColMajor, CblasLower, CblasNoTrans, (int)ng, (int)ng, 1.0, T, (int)ng, 0.0, mp->S, (int)ng);
}

static int finite_or_fail(hf__mp *mp, const double *v, size_t len) {
  for (size_t i = 0; i < len; ++i)
    if (!isfinite(v[i])) return fail(mp, HF_ENUMERIC, "non-finite result");
  return HF_OK;
}

int hf__mp_grand(hf__mp *mp, size_t n, const double *x, double *M) {
  if (!mp) return HF_EINVAL;
  if (n == 0) return HF_OK;
  if (!x || !M) return fail(mp, HF_EINVAL, "NULL argument");
  int st = assemble(mp, n, x);
  if (st) return st;
  const size_t N6 = 6 * n, nt = N6, nh = n * (mp->NL - 6);
  if ((st = factor(mp, n, nh + N6))) return st;
  schur(mp, n, N6);
  const double *S = mp->S;
  for (size_t i = 0; i < n; ++i)
    for (size_t a = 0; a < 6; ++a) {
      const size_t gi = a < 3 ? 3 * i + a : 3 * n + 3 * i + a - 3;
      const double di = a < 3 ? DF_ : DT_;
      for (size_t j = 0; j < n; ++j)
        for (size_t b = 0; b < 6; ++b) {
          const size_t gj = b < 3 ? 3 * j + b : 3 * n + 3 * j + b - 3;
          const double dj = b < 3 ? DF_ : DT_;
          const double v = gi >= gj ? S[gi + gj * nt] : S[gj + gi * nt]; /* nt = ld of S here */
          M[(6 * i + a) * N6 + 6 * j + b] = di * dj * v;
        }
    }
  return finite_or_fail(mp, M, N6 * N6);
}

int hf__mp_translational(hf__mp *mp, size_t n, const double *x, double *Mtt) {
  if (!mp) return HF_EINVAL;
  if (n == 0) return HF_OK;
  if (!x || !Mtt) return fail(mp, HF_EINVAL, "NULL argument");
  int st = assemble(mp, n, x);
  if (st) return st;
  const size_t N3 = 3 * n, nh = n * (mp->NL - 6);
  if ((st = factor(mp, n, nh + N3))) return st;
  schur(mp, n, N3);
  const double *S = mp->S;
  for (size_t r = 0; r < N3; ++r)
    for (size_t c = 0; c < N3; ++c) Mtt[r * N3 + c] = DF_ * DF_ * (r >= c ? S[r + c * N3] : S[c + r * N3]);
  return finite_or_fail(mp, Mtt, N3 * N3);
}

int hf__mp_apply(hf__mp *mp, size_t n, const double *x, const double *f, double *u) {
  if (!mp) return HF_EINVAL;
  if (n == 0) return HF_OK;
  if (!x || !f || !u) return fail(mp, HF_EINVAL, "NULL argument");
  for (size_t i = 0; i < 3 * n; ++i)
    if (!isfinite(f[i])) return fail(mp, HF_EINVAL, "non-finite force");
  int st = assemble(mp, n, x);
  if (st) return st;
  const size_t nt = n * mp->NL, nh = n * (mp->NL - 6), N3 = 3 * n;
  if ((st = factor(mp, n, nh))) return st;
  double *A = mp->A, *g = mp->vec, *w = mp->vec + N3;
  for (size_t i = 0; i < N3; ++i) g[i] = DF_ * f[i];
  /* w = G_Fh^T g; w <- G_hh^-1 w; u = dF (G_FF g - G_Fh w) (lower triangle only) */
  cblas_dgemv(CblasColMajor, CblasTrans, (int)N3, (int)nh, 1.0, A + nh, (int)nt, g, 1, 0.0, w, 1);
  cblas_dtrsv(CblasColMajor, CblasLower, CblasNoTrans, CblasNonUnit, (int)nh, A, (int)nt, w, 1);
  cblas_dtrsv(CblasColMajor, CblasLower, CblasTrans, CblasNonUnit, (int)nh, A, (int)nt, w, 1);
  cblas_dsymv(CblasColMajor, CblasLower, (int)N3, DF_, A + nh + nh * nt, (int)nt, g, 1, 0.0, u, 1);
  cblas_dgemv(CblasColMajor, CblasNoTrans, (int)N3, (int)nh, -DF_, A + nh, (int)nt, w, 1, 1.0, u, 1);
  return finite_or_fail(mp, u, N3);
}

/* Isolated pair on the z axis (sphere 1 at the origin, 2 at +s e_z): in the pair
 * frame G is block diagonal in m; only m = 0 and the even set of m = 1 carry
 * force/torque. Friction in g coordinates = (G^-1)_gg per sector. */
int hf__mp_pair_resistance(hf__mp *mp, double s, double out[10]) {
  if (!mp || !out) return HF_EINVAL;
  if (!isfinite(s)) return fail(mp, HF_EINVAL, "non-finite distance");
  if (!(s >= 2.0)) {
    snprintf(mp->msg, sizeof mp->msg, "pair overlaps (centre distance %.17g < 2 radii)", s);
    return HF_EDOMAIN;
  }
  const int L = mp->L, dm = 3 * L, N = 2 * dm;
  const double *K = hf__mp_coax(mp, s, 1);
  double Zs[2][16];
  double *A = mp->Z, *B = mp->P; /* N x N and N x 4 (N <= 6L fits NL^2) */
  for (int q = 0; q <= 1; ++q) {
    const double *Kq = K + mp->koff[q];
    memset(A, 0, sizeof(double) * N * N);
    for (int l = 1; l <= L; ++l)
      for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) {
          const int r = (l - 1) * 3 + a, c = (l - 1) * 3 + b;
          A[r * N + c] = A[(r + dm) * N + c + dm] = mp->self[l][3 * a + b];
        }
    for (int r = 0; r < dm; ++r)
      for (int c = 0; c < dm; ++c) {
        A[(r + dm) * N + c] = Kq[r * dm + c]; /* tests on 2, sources on 1 */
        A[c * N + r + dm] = Kq[r * dm + c];
      }
    /* g unknowns: n = 1 family 0 (force) and family 2 (torque) of both spheres */
    const int gi[4] = {0, 2, dm, dm + 2};
    /* A is symmetric, so row- and column-major agree; column-major avoids the
     * internal transposition (and allocation) of LAPACKE's row-major path */
    memset(B, 0, sizeof(double) * N * 4);
    for (int k = 0; k < 4; ++k) B[k * N + gi[k]] = 1.0;
    lapack_int info = LAPACKE_dposv_work(LAPACK_COL_MAJOR, 'L', N, 4, A, N, B, N);
    if (info != 0) return fail(mp, info < 0 ? HF_ELAPACK : HF_ENUMERIC, "pair system not positive definite");
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b) Zs[q][4 * a + b] = B[b * N + gi[a]];
  }
  /* physical friction entry = Zg / (d_a d_b); order (F1, T1, F2, T2) per sector:
   * m = 0: z components, m = 1 even set: F_x and T_y. */
  const double dd[4] = {DF_, DT_, DF_, DT_};
#define ZP(q, a, b) (Zs[q][4 * (a) + (b)] / (dd[a] * dd[b]))
  const double sixpi = 6 * PI_, fourpi = 4 * PI_, eightpi = 8 * PI_;
  out[0] = ZP(0, 0, 0) / sixpi;    /* X11A */
  out[1] = ZP(0, 0, 2) / sixpi;    /* X12A */
  out[2] = ZP(1, 0, 0) / sixpi;    /* Y11A */
  out[3] = ZP(1, 0, 2) / sixpi;    /* Y12A */
  out[4] = -ZP(1, 1, 0) / fourpi;  /* Y11B: T1y = -4 pi Y11B U1x */
  out[5] = -ZP(1, 1, 2) / fourpi;  /* Y12B */
  out[6] = ZP(0, 1, 1) / eightpi;  /* X11C */
  out[7] = ZP(0, 1, 3) / eightpi;  /* X12C */
  out[8] = ZP(1, 1, 1) / eightpi;  /* Y11C */
  out[9] = ZP(1, 1, 3) / eightpi;  /* Y12C */
#undef ZP
  return finite_or_fail(mp, out, 10);
}
