/* Laplace expansions and the fast multipole method (internal/laplace.h,
 * docs/laplace-fmm.md).
 *
 * Normalisation. With P_n^m the associated Legendre functions (Condon-Shortley
 * phase, P_n^{-m} = (-1)^m (n-m)!/(n+m)! P_n^m) and x = r (sin t cos f,
 * sin t sin f, cos t):
 *   regular   R_n^m(x) = r^n P_n^m(cos t) e^{i m f} / (n+m)!
 *   irregular I_n^m(x) = (n-m)! P_n^m(cos t) e^{i m f} / r^{n+1}
 * Both satisfy X_n^{-m} = (-1)^m conj(X_n^m), and (|y| < |x|)
 *   1/|x - y|       = sum_{n,m} conj(R_n^m(y)) I_n^m(x)
 *   R_n^m(x + y)    = sum_{k,l} R_k^l(x) R_{n-k}^{m-l}(y)
 *   I_n^m(x - y)    = sum_{k,l} conj(R_k^l(y)) I_{n+k}^{m+l}(x)
 *   I_n^m(x + y)    = sum_{k,l} (-1)^k conj(R_k^l(y)) I_{n+k}^{m+l}(x)
 * so that no translation needs a factorial. A multipole expansion is
 * Phi(c + x) = sum M_n^m I_n^m(x), M_n^m = sum q conj(R_n^m(y)); a local one
 * Phi(c + x) = sum L_n^m conj(R_n^m(x)). Real Phi gives M_n^{-m} =
 * (-1)^m conj(M_n^m) (the same for L), so only m >= 0 is stored: degree n
 * occupies [n^2, (n+1)^2) as Re X_n^0, Re X_n^1, Im X_n^1, ..., Re X_n^n,
 * Im X_n^n. Internally the translations work on "full" complex rows (all m,
 * real and imaginary parts in two arrays, degree n at offset n^2 + n + m). */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrofiber/common.h"
#include "internal/laplace.h"

#define FULL(p) ((size_t)((p) + 1) * (size_t)((p) + 1))

size_t hf__lap_ncoef(int p) { return FULL(p); }

/* Regular harmonics R_n^m(x), n <= N, all m, by the recurrences
 * R_m^m = -(x + iy)/(2m) R_{m-1}^{m-1},
 * R_n^m = ((2n-1) z R_{n-1}^m - r^2 R_{n-2}^m) / ((n+m)(n-m)). */
static void regular(int N, const double x[3], double *re, double *im) {
  const double r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2];
  double dr = 1.0, di = 0.0; /* R_m^m */
  for (int m = 0; m <= N; ++m) {
    if (m > 0) {
      const double s = -1.0 / (2.0 * m), nr = s * (x[0] * dr - x[1] * di), ni = s * (x[0] * di + x[1] * dr);
      dr = nr;
      di = ni;
    }
    double pr = 0.0, pi = 0.0, cr = dr, ci = di; /* R_{n-2}^m, R_{n-1}^m */
    for (int n = m; n <= N; ++n) {
      if (n > m) {
        const double a = (2.0 * n - 1.0) * x[2], b = 1.0 / ((double)(n + m) * (double)(n - m));
        const double nr = (a * cr - r2 * pr) * b, ni = (a * ci - r2 * pi) * b;
        pr = cr;
        pi = ci;
        cr = nr;
        ci = ni;
      }
      const size_t o = (size_t)n * (size_t)n + (size_t)n;
      const double sg = (m & 1) ? -1.0 : 1.0;
      re[o + (size_t)m] = cr;
      im[o + (size_t)m] = ci;
      re[o - (size_t)m] = sg * cr;
      im[o - (size_t)m] = -sg * ci;
    }
  }
}

/* Irregular harmonics I_n^m(x), n <= N, all m (x != 0), by
 * I_m^m = -(2m-1) (x + iy)/r^2 I_{m-1}^{m-1},
 * I_n^m = ((2n-1) z I_{n-1}^m - (n-1+m)(n-1-m) I_{n-2}^m) / r^2. */
static void irregular(int N, const double x[3], double *re, double *im) {
  const double r2 = x[0] * x[0] + x[1] * x[1] + x[2] * x[2], u = 1.0 / r2;
  double dr = 1.0 / sqrt(r2), di = 0.0;
  for (int m = 0; m <= N; ++m) {
    if (m > 0) {
      const double s = -(2.0 * m - 1.0) * u, nr = s * (x[0] * dr - x[1] * di), ni = s * (x[0] * di + x[1] * dr);
      dr = nr;
      di = ni;
    }
    double pr = 0.0, pi = 0.0, cr = dr, ci = di;
    for (int n = m; n <= N; ++n) {
      if (n > m) {
        const double a = (2.0 * n - 1.0) * x[2], b = (double)(n - 1 + m) * (double)(n - 1 - m);
        const double nr = (a * cr - b * pr) * u, ni = (a * ci - b * pi) * u;
        pr = cr;
        pi = ci;
        cr = nr;
        ci = ni;
      }
      const size_t o = (size_t)n * (size_t)n + (size_t)n;
      const double sg = (m & 1) ? -1.0 : 1.0;
      re[o + (size_t)m] = cr;
      im[o + (size_t)m] = ci;
      re[o - (size_t)m] = sg * cr;
      im[o - (size_t)m] = -sg * ci;
    }
  }
}

/* Stored (m >= 0) coefficients of order p -> full complex rows. */
static void unpack(int p, const double *A, double *re, double *im) {
  for (int n = 0; n <= p; ++n) {
    const double *a = A + (size_t)n * (size_t)n;
    const size_t o = (size_t)n * (size_t)n + (size_t)n;
    re[o] = a[0];
    im[o] = 0.0;
    for (int m = 1; m <= n; ++m) {
      const double sg = (m & 1) ? -1.0 : 1.0, r = a[2 * m - 1], i = a[2 * m];
      re[o + (size_t)m] = r;
      im[o + (size_t)m] = i;
      re[o - (size_t)m] = sg * r;
      im[o - (size_t)m] = -sg * i;
    }
  }
}

/* Stored index of Re X_n^m (m >= 0); Im X_n^m (m > 0) follows it. */
static inline size_t sre(int n, int m) { return (size_t)n * (size_t)n + (m ? (size_t)(2 * m - 1) : 0); }
static inline size_t fo(int n) { return (size_t)n * (size_t)n + (size_t)n; }

void hf__lap_p2m(int p, double q, const double y[3], double *M) {
  double re[FULL(HF__LAP_PMAX)], im[FULL(HF__LAP_PMAX)];
  regular(p, y, re, im);
  for (int n = 0; n <= p; ++n) {
    M[sre(n, 0)] += q * re[fo(n)];
    for (int m = 1; m <= n; ++m) {
      M[sre(n, m)] += q * re[fo(n) + (size_t)m];
      M[sre(n, m) + 1] -= q * im[fo(n) + (size_t)m];
    }
  }
}

/* Mp (order pp) += Mc (order pc) moved by d = child - parent:
 * Mp_n^m = sum_{j,k} Mc_j^k conj(R_{n-j}^{m-k}(d)). */
static void m2m_orders(int pc, int pp, int nv, const double *Mc, const double d[3], double *Mp) {
  double rr[FULL(HF__LAP_PMAX)], ri[FULL(HF__LAP_PMAX)], mr[FULL(HF__LAP_PMAX)], mi[FULL(HF__LAP_PMAX)];
  regular(pp, d, rr, ri);
  const size_t nc = FULL(pc), np = FULL(pp);
  for (int v = 0; v < nv; ++v) {
    unpack(pc, Mc + (size_t)v * nc, mr, mi);
    double *out = Mp + (size_t)v * np;
    for (int n = 0; n <= pp; ++n)
      for (int m = 0; m <= n; ++m) {
        double ar = 0.0, ai = 0.0;
        const int jt = n < pc ? n : pc;
        for (int j = 0; j <= jt; ++j) {
          const int t = n - j, k0 = (-j > m - t) ? -j : m - t, k1 = (j < m + t) ? j : m + t;
          const double *a = mr + fo(j), *b = mi + fo(j), *c = rr + fo(t) + m, *e = ri + fo(t) + m;
          for (int k = k0; k <= k1; ++k) { /* (a + ib)(c - ie), at index m - k of row t */
            ar += a[k] * c[-k] + b[k] * e[-k];
            ai += b[k] * c[-k] - a[k] * e[-k];
          }
        }
        out[sre(n, m)] += ar;
        if (m) out[sre(n, m) + 1] += ai;
      }
  }
}

void hf__lap_m2m(int p, int nv, const double *Mc, const double d[3], double *Mp) { m2m_orders(p, p, nv, Mc, d, Mp); }

/* Lt (order pl) += M2L of M (order pm) with the irregular table of d (order
 * >= pm + pl): L_n^m = (-1)^n sum_{j,k} M_j^k I_{j+n}^{k+m}(d). flip: the
 * table is of -d (I_N(-d) = (-1)^N I_N(d)), i.e. the term of j gets (-1)^j
 * and the sign (-1)^n cancels. */
static void m2l_table(int pm, int pl, int nv, const double *M, const double *ir, const double *ii, int flip,
                      double *Lt) {
  double mr[FULL(HF__LAP_PMAX)], mi[FULL(HF__LAP_PMAX)];
  const size_t nm = FULL(pm), nl = FULL(pl);
  for (int v = 0; v < nv; ++v) {
    unpack(pm, M + (size_t)v * nm, mr, mi);
    double *out = Lt + (size_t)v * nl;
    for (int n = 0; n <= pl; ++n) {
      const double sn = (!flip && (n & 1)) ? -1.0 : 1.0;
      for (int m = 0; m <= n; ++m) {
        double ar = 0.0, ai = 0.0;
        for (int j = 0; j <= pm; ++j) {
          const double *a = mr + fo(j), *b = mi + fo(j), *c = ir + fo(j + n) + m, *e = ii + fo(j + n) + m;
          double tr = 0.0, ti = 0.0;
          for (int k = -j; k <= j; ++k) {
            tr += a[k] * c[k] - b[k] * e[k];
            ti += a[k] * e[k] + b[k] * c[k];
          }
          if (flip && (j & 1)) {
            ar -= tr;
            ai -= ti;
          } else {
            ar += tr;
            ai += ti;
          }
        }
        out[sre(n, m)] += sn * ar;
        if (m) out[sre(n, m) + 1] += sn * ai;
      }
    }
  }
}

void hf__lap_m2l(int pm, int pl, int nv, const double *M, const double d[3], double *Lt) {
  double ir[FULL(2 * HF__LAP_PMAX)], ii[FULL(2 * HF__LAP_PMAX)];
  irregular(pm + pl, d, ir, ii);
  m2l_table(pm, pl, nv, M, ir, ii, 0, Lt);
}

/* Lc_a^b += sum_{n,m} Lp_n^m conj(R_{n-a}^{m-b}(d)). */
void hf__lap_l2l(int pp, int pc, int nv, const double *Lp, const double d[3], double *Lc) {
  double rr[FULL(HF__LAP_PMAX)], ri[FULL(HF__LAP_PMAX)], lr[FULL(HF__LAP_PMAX)], li[FULL(HF__LAP_PMAX)];
  regular(pp, d, rr, ri);
  const size_t np = FULL(pp), nc = FULL(pc);
  for (int v = 0; v < nv; ++v) {
    unpack(pp, Lp + (size_t)v * np, lr, li);
    double *out = Lc + (size_t)v * nc;
    for (int a = 0; a <= pc && a <= pp; ++a)
      for (int b = 0; b <= a; ++b) {
        double sr = 0.0, si = 0.0;
        for (int n = a; n <= pp; ++n) {
          const int t = n - a, m0 = (-n > b - t) ? -n : b - t, m1 = (n < b + t) ? n : b + t;
          const double *x = lr + fo(n), *y = li + fo(n), *c = rr + fo(t) - b, *e = ri + fo(t) - b;
          for (int m = m0; m <= m1; ++m) { /* (x + iy)(c - ie) at index m - b of row t */
            sr += x[m] * c[m] + y[m] * e[m];
            si += y[m] * c[m] - x[m] * e[m];
          }
        }
        out[sre(a, b)] += sr;
        if (b) out[sre(a, b) + 1] += si;
      }
  }
}

/* Full row value at (n, m), zero outside |m| <= n. */
static inline void at(const double *re, const double *im, int n, int m, double *r, double *i) {
  if (n < 0 || m > n || m < -n) {
    *r = *i = 0.0;
    return;
  }
  *r = re[fo(n) + m];
  *i = im[fo(n) + m];
}

/* Phi = sum L_n^m conj(R_n^m(x)); dR_n^m/dz = R_{n-1}^m,
 * dR/dx = (R_{n-1}^{m+1} - R_{n-1}^{m-1})/2, dR/dy = -i (R_{n-1}^{m-1} + R_{n-1}^{m+1})/2. */
void hf__lap_l2p(int p, const double *L, const double x[3], double *phi, double grad[3]) {
  double rr[FULL(HF__LAP_PMAX)], ri[FULL(HF__LAP_PMAX)], lr[FULL(HF__LAP_PMAX)], li[FULL(HF__LAP_PMAX)];
  regular(p, x, rr, ri);
  unpack(p, L, lr, li);
  double v = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
  for (int n = 0; n <= p; ++n)
    for (int m = -n; m <= n; ++m) {
      const double a = lr[fo(n) + m], b = li[fo(n) + m];
      v += a * rr[fo(n) + m] + b * ri[fo(n) + m]; /* Re((a + ib) conj(R)) */
      if (!grad || n == 0) continue;
      double pr, pi, qr, qi, zr, zi;
      at(rr, ri, n - 1, m + 1, &pr, &pi);
      at(rr, ri, n - 1, m - 1, &qr, &qi);
      at(rr, ri, n - 1, m, &zr, &zi);
      /* conj of the derivative: dx -> ((pr - qr) - i (pi - qi))/2, dy -> conj(-i (q + p)/2) = i conj(q + p)/2 */
      gz += a * zr + b * zi;
      gx += 0.5 * (a * (pr - qr) + b * (pi - qi));
      /* Re((a + ib) * i (c - ie)/2) with c + ie = q + p: = Re((a+ib)(e + ic))/2 = (a e - b c)/2 */
      gy += 0.5 * (a * (qi + pi) - b * (qr + pr));
    }
  *phi += v;
  if (grad) {
    grad[0] += gx;
    grad[1] += gy;
    grad[2] += gz;
  }
}

/* Phi = sum M_n^m I_n^m(x); dI_n^m/dz = -I_{n+1}^m,
 * dI/dx = (I_{n+1}^{m+1} - I_{n+1}^{m-1})/2, dI/dy = -i (I_{n+1}^{m+1} + I_{n+1}^{m-1})/2. */
void hf__lap_m2p(int p, const double *M, const double x[3], double *phi, double grad[3]) {
  double ir[FULL(HF__LAP_PMAX + 1)], ii[FULL(HF__LAP_PMAX + 1)], mr[FULL(HF__LAP_PMAX)], mi[FULL(HF__LAP_PMAX)];
  irregular(p + 1, x, ir, ii);
  unpack(p, M, mr, mi);
  double v = 0.0, gx = 0.0, gy = 0.0, gz = 0.0;
  for (int n = 0; n <= p; ++n)
    for (int m = -n; m <= n; ++m) {
      const double a = mr[fo(n) + m], b = mi[fo(n) + m];
      v += a * ir[fo(n) + m] - b * ii[fo(n) + m]; /* Re((a + ib)(c + ie)) */
      if (!grad) continue;
      double pr, pi, qr, qi;
      at(ir, ii, n + 1, m + 1, &pr, &pi);
      at(ir, ii, n + 1, m - 1, &qr, &qi);
      const double zr = ir[fo(n + 1) + m], zi = ii[fo(n + 1) + m];
      gz -= a * zr - b * zi;
      gx += 0.5 * (a * (pr - qr) - b * (pi - qi));
      /* Re((a + ib)(-i)(c + ie)/2), c + ie = p + q: = Re((a + ib)(e - ic))/2 = (a e + b c)/2 */
      gy += 0.5 * (a * (pi + qi) + b * (pr + qr));
    }
  *phi += v;
  if (grad) {
    grad[0] += gx;
    grad[1] += gy;
    grad[2] += gz;
  }
}
