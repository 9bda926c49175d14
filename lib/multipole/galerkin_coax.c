/* Pair blocks of the Galerkin matrix, G_ij = D^T Gcoax D: coaxial blocks by
 * 1-D Gauss-Legendre quadrature over the test sphere (docs/multipole-core.md, in real
 * harmonics), fitted once per handle by their exact form u^(n+n'-1) x cubic(u),
 * u = 2/D; real Wigner matrices D by interpolation (exact, equivalent to 4.2).
 *
 * Real-harmonic coaxial structure (why only one matrix per order m >= 1): with
 * the even set E = {Y^c, Psi^c, Phi^s} (meridional parts ~ cos m phi) and the odd
 * set O = {Y^s, Psi^s, -Phi^c} = rotation of E by pi/(2m) about the axis, the
 * coaxial operator is block diagonal (mirror y -> -y) and identical on E and O
 * (axial symmetry). So Gcoax restricted to order +-m is K_m on E and on O. */
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <cblas.h>
#include <lapacke.h>
#include "galerkin_impl.h"

#define PI_ 3.14159265358979323846

static const double R1[4] = {0.57735026918962576451, 0.81649658092772603273,
                             0.81649658092772603273, -0.57735026918962576451};

void hf__mp_self_block(int n, double S[9]) {
  double C[9], Ch[9], raw[9];
  const double N = n * (n + 1.0), sN = sqrt(N);
  hf__mp_force_to_lamb(n, C);
  for (int s = 0; s < 3; ++s) {
    Ch[3 * s + 0] = C[3 * s + 0];
    Ch[3 * s + 1] = C[3 * s + 1] / sN;
    Ch[3 * s + 2] = C[3 * s + 2] / sN;
  }
  const double dn = n, al = (dn + 1) / (2 * (2 * dn - 1)), be = (2 - dn) / (2 * dn * (2 * dn - 1));
  const double M[9] = {al, -(dn + 1), 0, be, 1, 0, 0, 0, -1};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      double v = 0;
      for (int k = 0; k < 3; ++k) v += M[3 * i + k] * Ch[3 * k + j];
      raw[3 * i + j] = v * (i == 0 ? 1.0 : sN);
    }
  memcpy(S, raw, sizeof raw);
  if (n == 1) { /* (g, h) = R1 (Yhat, Psihat) on rows and columns */
    double T[9];
    memcpy(T, S, sizeof T);
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) {
        double v = 0;
        for (int a = 0; a < 3; ++a)
          for (int b = 0; b < 3; ++b) {
            double ra = (i < 2 && a < 2) ? R1[2 * i + a] : (i == a ? 1.0 : 0.0);
            double rb = (j < 2 && b < 2) ? R1[2 * b + j] : (j == b ? 1.0 : 0.0);
            v += ra * T[3 * a + b] * rb;
          }
        S[3 * i + j] = v;
      }
  }
}

/* Lamb coefficients (rows P, D, R) of the unit f-basis densities (columns). */
void hf__mp_chat(int n, double Ch[9]) {
  double C[9];
  const double sN = sqrt(n * (n + 1.0));
  hf__mp_force_to_lamb(n, C);
  for (int s = 0; s < 3; ++s) {
    Ch[3 * s + 0] = C[3 * s + 0];
    Ch[3 * s + 1] = C[3 * s + 1] / sN;
    Ch[3 * s + 2] = C[3 * s + 2] / sN;
  }
  if (n == 1)
    for (int s = 0; s < 3; ++s) {
      double a = Ch[3 * s], b = Ch[3 * s + 1];
      Ch[3 * s] = a * R1[0] + b * R1[2];
      Ch[3 * s + 1] = a * R1[1] + b * R1[3];
    }
}

/* Test-function amplitude tables (called once from create). */
void hf__mp_init_tables(hf__mp *mp, int set) {
  const int L = mp->L, s = L + 1, nq = mp->nq[set];
  double *P = mp->leg, *dP = P + s * s, *mP = dP + s * s;
  for (int k = 0; k < nq; ++k) {
    hf__mp_legendre(&mp->lt, mp->qx[set][k], mp->qy[set][k], P, dP, mP);
    for (int m = 0; m <= L; ++m) {
      const int nmin = m > 1 ? m : 1;
      const double fac = mp->qw[set][k] * (m == 0 ? 2 * PI_ : PI_);
      double *t = mp->test[set] + mp->toff[set][m] + k;
      for (int n = nmin; n <= L; ++n) {
        const double isN = 1.0 / sqrt(n * (n + 1.0));
        const double p = P[n * s + m], d = dP[n * s + m], q = mP[n * s + m];
        double a[3][3] = {{p, 0, 0}, {0, d * isN, -q * isN}, {0, -q * isN, d * isN}};
        if (n == 1)
          for (int c = 0; c < 3; ++c) {
            double y = a[0][c], ps = a[1][c];
            a[0][c] = R1[0] * y + R1[1] * ps;
            a[1][c] = R1[2] * y + R1[3] * ps;
          }
        for (int f = 0; f < 3; ++f)
          for (int c = 0; c < 3; ++c) t[((size_t)((n - nmin) * 3 + f) * 3 + c) * nq] = fac * a[f][c];
      }
    }
  }
}

/* Legendre tables at all nq nodes at once (node index innermost, so that the
 * recurrences vectorise): arrays [(n (L+1) + m) nq + k]. */
static void legendre_nodes(const hf__mp_legtab *t, int nq, const double *x, const double *y, const double *iy,
                           double *restrict P, double *restrict dP, double *restrict mP, double *restrict ym) {
  const int L = t->L, s = L + 1;
  for (int k = 0; k < nq; ++k) ym[k] = 1.0;
  for (int m = 0; m <= L; ++m) {
    const double pmm = t->pmm[m], p1 = t->p1[m];
    double *restrict q0 = P + (size_t)(m * s + m) * nq;
    for (int k = 0; k < nq; ++k) q0[k] = pmm;
    if (m + 1 <= L) {
      double *restrict q1 = P + (size_t)((m + 1) * s + m) * nq;
      for (int k = 0; k < nq; ++k) q1[k] = p1 * x[k] * pmm;
    }
    for (int n = m + 2; n <= L; ++n) {
      const double A = t->A[n * s + m], B = t->B[n * s + m];
      double *restrict qn = P + (size_t)(n * s + m) * nq;
      const double *q1 = P + (size_t)((n - 1) * s + m) * nq, *q2 = P + (size_t)((n - 2) * s + m) * nq;
      for (int k = 0; k < nq; ++k) qn[k] = A * (x[k] * q1[k] - B * q2[k]);
    }
    /* P = y^m q, m P / y */
    for (int n = m; n <= L; ++n) {
      double *restrict pn = P + (size_t)(n * s + m) * nq, *restrict mn = mP + (size_t)(n * s + m) * nq;
      for (int k = 0; k < nq; ++k) {
        const double v = ym[k] * pn[k];
        pn[k] = v;
        mn[k] = m * v * iy[k];
      }
    }
    for (int k = 0; k < nq; ++k) ym[k] *= y[k];
  }
  for (int n = 0; n <= L; ++n)
    for (int m = 0; m <= n; ++m) {
      double *restrict dn = dP + (size_t)(n * s + m) * nq;
      const double *pn = P + (size_t)(n * s + m) * nq;
      if (m < n) {
        const double dc = t->dc[n * s + m];
        const double *pu = P + (size_t)(n * s + m + 1) * nq;
        for (int k = 0; k < nq; ++k) dn[k] = m * x[k] * iy[k] * pn[k] - dc * pu[k];
      } else {
        for (int k = 0; k < nq; ++k) dn[k] = m * x[k] * iy[k] * pn[k];
      }
    }
}

static void coax_compute(hf__mp *mp, double D, int mmax, double *K, int set) {
  if (set < 0) set = 0;
  const int L = mp->L, s = L + 1, nq = mp->nq[set];
  const double *qx = mp->qx[set], *qy = mp->qy[set];
  const size_t *toff = mp->toff[set];
  const size_t s2 = (size_t)s * s * nq;
  double *P = mp->leg, *dP = P + s2, *mP = dP + s2, *w = mP + s2;
  double *xj = w, *yj = w + nq, *iy = w + 2 * nq, *cd = w + 3 * nq, *sd = w + 4 * nq, *ir = w + 5 * nq,
         *rn = w + 6 * nq, *ym = w + 7 * nq;
  /* source-centred coordinates of the test nodes (sphere j at 0, i at D e_z) */
  for (int k = 0; k < nq; ++k) {
    const double xi = qx[k], yi = qy[k], zz = D + xi;
    const double rho = sqrt(yi * yi + zz * zz), r1 = 1.0 / rho;
    xj[k] = zz * r1;
    yj[k] = yi * r1;
    iy[k] = rho / yi;
    cd[k] = xj[k] * xi + yj[k] * yi; /* cos, sin of theta_j - theta_i */
    sd[k] = yj[k] * xi - xj[k] * yi;
    ir[k] = r1;
    rn[k] = 1.0;
  }
  legendre_nodes(&mp->lt, nq, xj, yj, iy, P, dP, mP, ym);
  for (int n = 1; n <= L; ++n) {
    for (int k = 0; k < nq; ++k) rn[k] *= ir[k]; /* rho^-n */
    const double dn = n, al = (dn + 1) / (2 * (2 * dn - 1)), be = (2 - dn) / (2 * dn * (2 * dn - 1));
    const double *Ch = mp->Chat[n];
    const int mtop = n < mmax ? n : mmax;
    for (int m = 0; m <= mtop; ++m) {
      const int nmin = m > 1 ? m : 1;
      const double *p = P + (size_t)(n * s + m) * nq, *d = dP + (size_t)(n * s + m) * nq,
                   *q = mP + (size_t)(n * s + m) * nq;
      for (int f = 0; f < 3; ++f) {
        /* weights of the P, D, R Lamb modes in the unit density f */
        const double cP = Ch[f], cD = Ch[3 + f], cR = Ch[6 + f];
        double *restrict o = mp->src + toff[m] + (size_t)(((n - nmin) * 3 + f) * 3) * nq; /* [col][c][k] */
        for (int k = 0; k < nq; ++k) {
          const double r2 = ir[k] * ir[k];
          const double a = (cP * al - cD * (dn + 1) * r2) * rn[k]; /* radial profile */
          const double b = (cP * be + cD * r2) * rn[k];            /* Psi profile */
          const double c = -cR * rn[k] * ir[k];                    /* Phi profile */
          const double vr = a * p[k], vt = b * d[k] - c * q[k], vp = -b * q[k] + c * d[k];
          o[k] = vr * cd[k] - vt * sd[k];
          o[nq + k] = vr * sd[k] + vt * cd[k];
          o[2 * nq + k] = vp;
        }
      }
    }
  }
  /* K_m[row][col] = sum over nodes and components of test * source; rows of
   * degree >= 2 are Yhat (radial only) or Psihat/Phihat (tangential only). */
  for (int m = 0; m <= mmax; ++m) {
    const int dm = mp->kdim[m], nmin = m > 1 ? m : 1;
    const double *T = mp->test[set] + toff[m], *S = mp->src + toff[m];
    double *Km = K + mp->koff[m];
    for (int r = 0; r < dm; ++r) {
      const int n = nmin + r / 3, f = r % 3;
      const int c0 = (n >= 2 && f > 0) || f == 2 ? 1 : 0, c1 = (n >= 2 && f == 0) ? 1 : 3;
      const double *tr = T + (size_t)(3 * r + c0) * nq;
      const int len = (c1 - c0) * nq;
      for (int c = 0; c < dm; ++c) {
        const double *sc = S + (size_t)(3 * c + c0) * nq;
        double a[8] = {0, 0, 0, 0, 0, 0, 0, 0}; /* independent partial sums */
        int k = 0;
        for (; k + 8 <= len; k += 8)
          for (int j = 0; j < 8; ++j) a[j] += tr[k + j] * sc[k + j];
        double acc = ((a[0] + a[4]) + (a[1] + a[5])) + ((a[2] + a[6]) + (a[3] + a[7]));
        for (; k < len; ++k) acc += tr[k] * sc[k];
        Km[r * dm + c] = acc;
      }
    }
  }
}

/* Fit the polynomial representation (called once from create): for every power
 * p = n + n' - 1, least squares on the absolute entries (rows u_j^p u_j^k), so
 * that the small far-field samples are not amplified. */
int hf__mp_fit_coax(hf__mp *mp) {
  enum { NS = 8 };
  const int L = mp->L;
  const size_t KS = mp->koff[L + 1];
  double *B = malloc(sizeof(double) * NS * KS), *W = malloc(sizeof(double) * NS * KS), A[NS * 4], u[NS];
  size_t *idx = malloc(sizeof(size_t) * KS);
  int st = HF_OK;
  if (!B || !W || !idx) st = HF_ENOMEM;
  for (int m = 0; m <= L && !st; ++m) { /* entry (m; r, c) is u^(n + n' - 1) times its cubic */
    const int dm = mp->kdim[m], nmin = m > 1 ? m : 1;
    for (int r = 0; r < dm; ++r)
      for (int c = 0; c < dm; ++c)
        mp->kpow[mp->koff[m] + (size_t)r * dm + c] = (unsigned char)(2 * nmin + r / 3 + c / 3 - 1);
  }
  for (int j = 0; j < NS && !st; ++j) {
    /* Chebyshev points in u on [1/4, 1] (D from 2 to 8), most accurate nodes */
    u[j] = 0.625 + 0.375 * cos(PI_ * (j + 0.5) / NS);
    coax_compute(mp, 2.0 / u[j], L, B + (size_t)j * KS, 0);
  }
  for (int p = 1; p <= 2 * L - 1 && !st; ++p) {
    size_t cnt = 0;
    for (int m = 0; m <= L; ++m) {
      const int dm = mp->kdim[m], nmin = m > 1 ? m : 1;
      for (int r = 0; r < dm; ++r)
        for (int c = 0; c < dm; ++c)
          if (nmin + r / 3 + nmin + c / 3 - 1 == p) idx[cnt++] = mp->koff[m] + (size_t)r * dm + c;
    }
    if (!cnt) continue;
    for (int j = 0; j < NS; ++j) {
      const double up = pow(u[j], p);
      for (int k = 0; k < 4; ++k) A[4 * j + k] = up * pow(u[j], k);
      for (size_t e = 0; e < cnt; ++e) W[(size_t)j * cnt + e] = B[(size_t)j * KS + idx[e]];
    }
    lapack_int info = LAPACKE_dgels(LAPACK_ROW_MAJOR, 'N', NS, 4, (lapack_int)cnt, A, 4, W, (lapack_int)cnt);
    if (info != 0) {
      st = HF_ELAPACK;
      break;
    }
    for (int k = 0; k < 4; ++k)
      for (size_t e = 0; e < cnt; ++e) mp->kpoly[(size_t)k * KS + idx[e]] = W[(size_t)k * cnt + e];
  }
  free(B);
  free(W);
  free(idx);
  return st;
}

static void coax_poly(const hf__mp *mp, double D, int mmax, double *K) {
  const int L = mp->L;
  const size_t KS = mp->koff[L + 1], end = mp->koff[mmax + 1];
  const double u = 2.0 / D;
  double up[2 * HF__MP_LMAX + 1];
  up[0] = 1.0;
  for (int k = 1; k <= 2 * L; ++k) up[k] = up[k - 1] * u;
  const double *restrict c0 = mp->kpoly, *restrict c1 = c0 + KS, *restrict c2 = c1 + KS, *restrict c3 = c2 + KS;
  const unsigned char *restrict pw = mp->kpow;
  for (size_t e = 0; e < end; ++e) /* one flat loop: the entries of all sectors in order */
    K[e] = up[pw[e]] * (c0[e] + u * (c1[e] + u * (c2[e] + u * c3[e])));
}

void hf__mp_coax_into(const hf__mp *mp, double D, int mmax, double *K) { coax_poly(mp, D, mmax, K); }

const double *hf__mp_coax(hf__mp *mp, double D, int mmax) {
  if (mp->poly) {
    coax_poly(mp, D, mmax, mp->kbuf);
    return mp->kbuf;
  }
  for (int c = 0; c < HF__MP_NCACHE; ++c)
    if (mp->cache_m[c] >= mmax && mp->cache_d[c] == D) return mp->cache_K + (size_t)c * mp->koff[mp->L + 1];
  const int c = mp->cache_next;
  mp->cache_next = (c + 1) % HF__MP_NCACHE;
  double *K = mp->cache_K + (size_t)c * mp->koff[mp->L + 1];
  coax_compute(mp, D, mmax, K, -1);
  mp->cache_d[c] = D;
  mp->cache_m[c] = mmax;
  return K;
}

size_t hf__mp_wigner_size(int L) {
  size_t t = 0;
  for (int n = 1; n <= L; ++n) t += (size_t)(2 * n + 1) * (2 * n + 1);
  return t;
}

/* Choose, for every degree n >= 2, 2n+1 well-spread points (best of a few
 * deterministic candidate sets by the 1-norm condition number) and store the
 * inverse of their harmonic matrix (called once from create). */
int hf__mp_init_wigner(hf__mp *mp) {
  const int L = mp->L;
  double Y[(HF__MP_LMAX + 1) * (HF__MP_LMAX + 1)], A[33 * 33], B[33 * 33], pts[3 * 33];
  lapack_int ip[33];
  size_t off = 0;
  unsigned seed = 2463534242u;
  for (int n = 1; n <= L; ++n) {
    const int w = 2 * n + 1;
    double best = 1e300;
    for (int cand = 0; cand < 24 && n > 1; ++cand) {
      for (int k = 0; k < w; ++k) { /* jittered Fibonacci points */
        seed ^= seed << 13; seed ^= seed >> 17; seed ^= seed << 5;
        const double jit = (seed & 0xffff) / 65536.0 - 0.5;
        const double z = 1 - (2.0 * k + 1 + 0.5 * jit) / w, r = sqrt((1 - z) * (1 + z));
        const double ph = k * 2.399963229728653 + cand * 0.37 + jit;
        pts[3 * k] = r * cos(ph);
        pts[3 * k + 1] = r * sin(ph);
        pts[3 * k + 2] = z;
        hf__mp_ylm_real_n(&mp->lt, n, pts + 3 * k, Y);
        for (int m = 0; m < w; ++m) A[k * w + m] = Y[n * n + m];
      }
      double an = 0;
      for (int c = 0; c < w; ++c) {
        double sc = 0;
        for (int r = 0; r < w; ++r) sc += fabs(A[r * w + c]);
        an = an > sc ? an : sc;
      }
      memcpy(B, A, sizeof(double) * w * w);
      if (LAPACKE_dgetrf_work(LAPACK_ROW_MAJOR, w, w, B, w, ip) != 0) continue;
      if (LAPACKE_dgetri(LAPACK_ROW_MAJOR, w, B, w, ip) != 0) continue;
      double bn = 0;
      for (int c = 0; c < w; ++c) {
        double sc = 0;
        for (int r = 0; r < w; ++r) sc += fabs(B[r * w + c]);
        bn = bn > sc ? bn : sc;
      }
      if (an * bn < best) {
        best = an * bn;
        memcpy(mp->wyi + off, B, sizeof(double) * w * w);
        memcpy(mp->wu + 3 * (n * n - 1), pts, sizeof(double) * 3 * w);
      }
    }
    if (n > 1 && !(best < 1e3)) return HF_ENUMERIC;
    off += (size_t)w * w;
  }
  return HF_OK;
}

int hf__mp_wigner(hf__mp *mp, const double Q[9], double *D) { return hf__mp_wigner_ws(mp, Q, D, mp->wr); }

int hf__mp_wigner_ws(const hf__mp *mp, const double Q[9], double *D, double *wr) {
  const int L = mp->L, nh = (L + 1) * (L + 1);
  /* n = 1: Y_1m ~ (y, z, x) for m = -1, 0, 1, so D_1[m][m'] = Q[c(m)][c(m')] */
  static const int cm[3] = {1, 2, 0};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < 3; ++b) D[3 * a + b] = Q[3 * cm[a] + cm[b]];
  /* n >= 2: Y_n(Q^T v_k) = Y_n(v_k) D_n, so D_n = Y_n(v)^-1 Y_n(Q^T v) */
  size_t off = 9;
  for (int n = 2; n <= L; ++n) {
    const int w = 2 * n + 1;
    double *Yq = wr;
    for (int k = 0; k < w; ++k) {
      const double *u = mp->wu + 3 * (n * n - 1 + k);
      const double v[3] = {Q[0] * u[0] + Q[3] * u[1] + Q[6] * u[2], Q[1] * u[0] + Q[4] * u[1] + Q[7] * u[2],
                           Q[2] * u[0] + Q[5] * u[1] + Q[8] * u[2]};
      hf__mp_ylm_real_n(&mp->lt, n, v, wr + (size_t)(2 * L + 1) * w + (size_t)k * nh);
      memcpy(Yq + (size_t)k * w, wr + (size_t)(2 * L + 1) * w + (size_t)k * nh + n * n, sizeof(double) * w);
    }
    const double *Bi = mp->wyi + off;
    double *Dn = D + off;
    for (int i = 0; i < w; ++i) {
      double *restrict d = Dn + (size_t)i * w;
      for (int j = 0; j < w; ++j) d[j] = 0.0;
      for (int k = 0; k < w; ++k) {
        const double c = Bi[(size_t)i * w + k];
        const double *restrict y = Yq + (size_t)k * w;
        for (int j = 0; j < w; ++j) d[j] += c * y[j];
      }
    }
    off += (size_t)w * w;
  }
  return HF_OK;
}

/* G = Dbig^T Gcoax(K) Dbig, N_L x N_L row-major, rows in hf__mp_idx order and
 * columns in hf__mp_cidx order (see the header comment). */
void hf__mp_rotate_block(hf__mp *mp, const double *K, const double *D, double *G) {
  const int L = mp->L;
  const size_t NL = mp->NL;
  double *Z = mp->Z;
  size_t doff[HF__MP_LMAX + 2];
  doff[1] = 0;
  for (int n = 1; n <= L; ++n) doff[n + 1] = doff[n] + (size_t)(2 * n + 1) * (2 * n + 1);
  /* Z = Gcoax Dbig: every row has one coaxial entry per source (n, sigma). */
  for (int np = 1; np <= L; ++np)
    for (int mp_ = -np; mp_ <= np; ++mp_) {
      const int q = mp_ < 0 ? -mp_ : mp_, nmin = q > 1 ? q : 1, dm = mp->kdim[q];
      const double *Kq = K + mp->koff[q];
      for (int tau = 0; tau < 3; ++tau) {
        double *z = Z + hf__mp_idx(np, mp_, tau) * NL;
        memset(z, 0, sizeof(double) * NL);
        const int even = (q == 0) || ((mp_ > 0) == (tau < 2));
        const double st = (tau < 2) ? 1.0 : -1.0;
        const double *krow = Kq + (size_t)((np - nmin) * 3 + tau) * dm;
        for (int n = nmin; n <= L; ++n) {
          const int w = 2 * n + 1;
          const double *Dn = D + doff[n];
          for (int sg = 0; sg < 3; ++sg) {
            double coef = krow[(n - nmin) * 3 + sg];
            int mu;
            if (q == 0) mu = 0;
            else if (even) mu = sg < 2 ? q : -q;
            else {
              mu = sg < 2 ? -q : q;
              coef *= st * (sg < 2 ? 1.0 : -1.0);
            }
            const double *drow = Dn + (size_t)(mu + n) * w;
            double *zc = z + hf__mp_cidx(n, -n, sg);
            for (int m = 0; m < w; ++m) zc[m] = coef * drow[m];
          }
        }
      }
    }
  /* G = Dbig^T Z per degree n': the rows (n', m, tau) with m outer and tau inner
   * are a w x 3NL row-major block, so G_block = D_n'^T Z_block, one dgemm each
   * (BLAS kernels are dispatched for the running CPU; this file is compiled for
   * the baseline ISA) */
  for (int np = 1; np <= L; ++np) {
    const int w = 2 * np + 1, len = (int)(3 * NL);
    cblas_dgemm(CblasRowMajor, CblasTrans, CblasNoTrans, w, len, w, 1.0, D + doff[np], w,
                Z + hf__mp_idx(np, -np, 0) * NL, len, 0.0, G + hf__mp_idx(np, -np, 0) * NL, len);
  }
}

void hf__mp_pair_block_raw(hf__mp *mp, double dist, const double e[3], double *G) {
  double Q[9];
  hf__mp_frame(e, Q);
  const double *K = hf__mp_coax(mp, dist, mp->L);
  hf__mp_wigner(mp, Q, mp->D);
  hf__mp_rotate_block(mp, K, mp->D, G);
}

int hf__mp_pair_block(hf__mp *mp, double dist, const double e[3], double *G) {
  if (!(dist >= 2.0) || !isfinite(dist)) return HF_EDOMAIN;
  const size_t NL = mp->NL;
  hf__mp_pair_block_raw(mp, dist, e, mp->P);
  for (int n = 1; n <= mp->L; ++n) /* columns back to hf__mp_idx order */
    for (int m = -n; m <= n; ++m)
      for (int f = 0; f < 3; ++f) {
        const size_t c = hf__mp_idx(n, m, f), cr = hf__mp_cidx(n, m, f);
        for (size_t r = 0; r < NL; ++r) G[r * NL + c] = mp->P[r * NL + cr];
      }
  return HF_OK;
}
