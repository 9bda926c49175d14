/* Pair blocks of the Galerkin matrix: coaxial blocks by 1-D Gauss-Legendre
 * quadrature over the test sphere (multipole.md 4.3, in real harmonics), real
 * Wigner matrices by exact quadrature (4.2), and G_ij = D^T Gcoax D.
 *
 * Real-harmonic coaxial structure (why only one matrix per order m >= 1): with
 * the even set E = {Y^c, Psi^c, Phi^s} (meridional parts ~ cos m phi) and the odd
 * set O = {Y^s, Psi^s, -Phi^c} = rotation of E by pi/(2m) about the axis, the
 * coaxial operator is block diagonal (mirror y -> -y) and identical on E and O
 * (axial symmetry). So Gcoax restricted to order +-m is K_m on E and on O. */
#include <math.h>
#include <string.h>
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
void hf__mp_chat(int n, double Ch[9]);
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
void hf__mp_init_tables(hf__mp *mp, int set);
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

static void coax_compute(hf__mp *mp, double D, int mmax, double *K) {
  const int set = D < 2.5 ? 0 : (D < 4.0 ? 1 : (D < 6.0 ? 2 : 3));
  const int L = mp->L, s = L + 1, nq = mp->nq[set];
  const double *qx = mp->qx[set], *qy = mp->qy[set];
  const size_t *toff = mp->toff[set];
  double *P = mp->leg, *dP = P + s * s, *mP = dP + s * s;
  for (int k = 0; k < nq; ++k) {
    const double xi = qx[k], yi = qy[k];
    const double zz = D + xi, rho = sqrt(yi * yi + zz * zz);
    const double xj = zz / rho, yj = yi / rho;
    const double cd = xj * xi + yj * yi, sd = yj * xi - xj * yi; /* theta_j - theta_i */
    hf__mp_legendre(&mp->lt, xj, yj, P, dP, mP);
    for (int n = 1; n <= L; ++n) {
      double ab[5];
      hf__mp_lamb_radial(n, rho, ab);
      const double *Ch = mp->Chat[n];
      const int mtop = n < mmax ? n : mmax;
      for (int m = 0; m <= mtop; ++m) {
        const int nmin = m > 1 ? m : 1;
        const double p = P[n * s + m], d = dP[n * s + m], q = mP[n * s + m];
        const double u[3][3] = {{ab[0] * p, ab[1] * d, -ab[1] * q},
                                {ab[2] * p, ab[3] * d, -ab[3] * q},
                                {0, -ab[4] * q, ab[4] * d}};
        double *o = mp->src + toff[m] + (size_t)(n - nmin) * 9 * nq + k; /* [col][c][k] */
        for (int f = 0; f < 3; ++f) {
          double v[3];
          for (int c = 0; c < 3; ++c) v[c] = Ch[f] * u[0][c] + Ch[3 + f] * u[1][c] + Ch[6 + f] * u[2][c];
          o[(3 * f) * nq] = v[0] * cd - v[1] * sd;
          o[(3 * f + 1) * nq] = v[0] * sd + v[1] * cd;
          o[(3 * f + 2) * nq] = v[2];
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

const double *hf__mp_coax(hf__mp *mp, double D, int mmax) {
  for (int c = 0; c < HF__MP_NCACHE; ++c)
    if (mp->cache_m[c] >= mmax && mp->cache_d[c] == D) return mp->cache_K + (size_t)c * mp->koff[mp->L + 1];
  const int c = mp->cache_next;
  mp->cache_next = (c + 1) % HF__MP_NCACHE;
  double *K = mp->cache_K + (size_t)c * mp->koff[mp->L + 1];
  coax_compute(mp, D, mmax, K);
  mp->cache_d[c] = D;
  mp->cache_m[c] = mmax;
  return K;
}

size_t hf__mp_wigner_size(int L) {
  size_t t = 0;
  for (int n = 1; n <= L; ++n) t += (size_t)(2 * n + 1) * (2 * n + 1);
  return t;
}

int hf__mp_wigner(hf__mp *mp, const double Q[9], double *D) {
  const int L = mp->L, nh = (L + 1) * (L + 1), nw = mp->nw;
  for (int k = 0; k < nw; ++k) {
    const double *u = mp->wu + 3 * k;
    const double v[3] = {Q[0] * u[0] + Q[3] * u[1] + Q[6] * u[2], Q[1] * u[0] + Q[4] * u[1] + Q[7] * u[2],
                         Q[2] * u[0] + Q[5] * u[1] + Q[8] * u[2]};
    hf__mp_ylm_real(&mp->lt, v, mp->wr + (size_t)k * nh);
  }
  size_t off = 0;
  for (int n = 1; n <= L; ++n) {
    const int w = 2 * n + 1;
    double *Dn = D + off;
    memset(Dn, 0, sizeof(double) * w * w);
    for (int k = 0; k < nw; ++k) {
      const double *a = mp->wy + (size_t)k * nh + n * n, *b = mp->wr + (size_t)k * nh + n * n;
      for (int i = 0; i < w; ++i) {
        const double ai = a[i];
        for (int j = 0; j < w; ++j) Dn[i * w + j] += ai * b[j];
      }
    }
    off += (size_t)w * w;
  }
  return HF_OK;
}

/* G = Dbig^T Gcoax(K) Dbig, N_L x N_L row-major (see the header comment). */
void hf__mp_rotate_block(hf__mp *mp, const double *K, const double *D, double *G);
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
            double *zc = z + hf__mp_idx(n, -n, sg);
            for (int m = 0; m < w; ++m) zc[3 * m] = coef * drow[m];
          }
        }
      }
    }
  /* G = Dbig^T Z, per (n', tau) row group */
  for (int np = 1; np <= L; ++np) {
    const int w = 2 * np + 1;
    const double *Dn = D + doff[np];
    for (int tau = 0; tau < 3; ++tau)
      for (int a = 0; a < w; ++a) {
        double *g = G + hf__mp_idx(np, a - np, tau) * NL;
        memset(g, 0, sizeof(double) * NL);
        for (int b = 0; b < w; ++b) {
          const double c = Dn[(size_t)b * w + a];
          const double *z = Z + hf__mp_idx(np, b - np, tau) * NL;
          for (size_t col = 0; col < NL; ++col) g[col] += c * z[col];
        }
      }
  }
}

int hf__mp_pair_block(hf__mp *mp, double dist, const double e[3], double *G) {
  double Q[9];
  if (!(dist >= 2.0) || !isfinite(dist)) return HF_EDOMAIN;
  hf__mp_frame(e, Q);
  const double *K = hf__mp_coax(mp, dist, mp->L);
  hf__mp_wigner(mp, Q, mp->D);
  hf__mp_rotate_block(mp, K, mp->D, G);
  return HF_OK;
}
