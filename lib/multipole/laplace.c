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
#include "internal/threads.h"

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

/* Four expansions at once (the translations below, the M2L's VB = 4), two
 * by two in the lanes of a 16-byte vector where the compiler has vector
 * types (SSE2 and NEON registers): as loops over the expansions with arrays
 * of sums, GCC vectorizes the inner sums instead and keeps their order by
 * adding one lane at a time. */
#if defined(__GNUC__)
typedef double pair2 __attribute__((vector_size(2 * sizeof(double))));
static inline pair2 pair2_load(const double *x) {
  pair2 v;
  memcpy(&v, x, sizeof v);
  return v;
}
static inline void pair2_store(double *x, pair2 v) { memcpy(x, &v, sizeof v); }
#endif

#if defined(__GNUC__)
#define LANES_PMAX 20 /* orders of the four-lane translations (stack arrays) */
/* Four expansions of order p, np reals apart, as full rows with the four
 * values of each (n, m) side by side. */
static void unpack4(int p, const double *A, size_t np, double *re, double *im) {
  for (int v = 0; v < 4; ++v) {
    const double *Av = A + (size_t)v * np;
    for (int n = 0; n <= p; ++n) {
      const double *a = Av + (size_t)n * (size_t)n;
      const size_t o = fo(n);
      re[4 * o + (size_t)v] = a[0];
      im[4 * o + (size_t)v] = 0.0;
      for (int m = 1; m <= n; ++m) {
        const double sg = (m & 1) ? -1.0 : 1.0, r = a[2 * m - 1], i = a[2 * m];
        re[4 * (o + (size_t)m) + (size_t)v] = r;
        im[4 * (o + (size_t)m) + (size_t)v] = i;
        re[4 * (o - (size_t)m) + (size_t)v] = sg * r;
        im[4 * (o - (size_t)m) + (size_t)v] = -sg * i;
      }
    }
  }
}

static void add4(double *out, size_t stride, size_t at, int imag, pair2 r0, pair2 r1, pair2 i0, pair2 i1) {
  double r[4], i[4];
  pair2_store(r, r0);
  pair2_store(r + 2, r1);
  pair2_store(i, i0);
  pair2_store(i + 2, i1);
  for (int v = 0; v < 4; ++v) {
    out[(size_t)v * stride + at] += r[v];
    if (imag) out[(size_t)v * stride + at + 1] += i[v];
  }
}

/* m2m_orders for four expansions at once (pc, pp <= LANES_PMAX). */
static void m2m4(int pc, int pp, const double *Mc, size_t nc, const double d[3], double *Mp, size_t np) {
  double rr[FULL(LANES_PMAX)], ri[FULL(LANES_PMAX)], mr[4 * FULL(LANES_PMAX)], mi[4 * FULL(LANES_PMAX)];
  regular(pp, d, rr, ri);
  unpack4(pc, Mc, nc, mr, mi);
  for (int n = 0; n <= pp; ++n)
    for (int m = 0; m <= n; ++m) {
      pair2 r0 = {0.0, 0.0}, r1 = r0, i0 = r0, i1 = r0;
      const int jt = n < pc ? n : pc;
      for (int j = 0; j <= jt; ++j) {
        const int t = n - j, k0 = (-j > m - t) ? -j : m - t, k1 = (j < m + t) ? j : m + t;
        const double *c = rr + fo(t) + m, *e = ri + fo(t) + m;
        for (int k = k0; k <= k1; ++k) { /* (a + ib)(c - ie), at index m - k of row t */
          const size_t at = 4 * (size_t)((ptrdiff_t)fo(j) + k);
          const pair2 a0 = pair2_load(mr + at), a1 = pair2_load(mr + at + 2), b0 = pair2_load(mi + at),
                      b1 = pair2_load(mi + at + 2);
          const double cc = c[-k], ee = e[-k];
          r0 += a0 * cc + b0 * ee;
          r1 += a1 * cc + b1 * ee;
          i0 += b0 * cc - a0 * ee;
          i1 += b1 * cc - a1 * ee;
        }
      }
      add4(Mp, np, sre(n, m), m != 0, r0, r1, i0, i1);
    }
}

/* l2l_orders for four expansions at once (pp, pc <= LANES_PMAX). */
static void l2l4(int pp, int pc, const double *Lp, size_t np, const double d[3], double *Lc, size_t nc) {
  double rr[FULL(LANES_PMAX)], ri[FULL(LANES_PMAX)], lr[4 * FULL(LANES_PMAX)], li[4 * FULL(LANES_PMAX)];
  regular(pp, d, rr, ri);
  unpack4(pp, Lp, np, lr, li);
  for (int a = 0; a <= pc && a <= pp; ++a)
    for (int b = 0; b <= a; ++b) {
      pair2 r0 = {0.0, 0.0}, r1 = r0, i0 = r0, i1 = r0;
      for (int n = a; n <= pp; ++n) {
        const int t = n - a, m0 = (-n > b - t) ? -n : b - t, m1 = (n < b + t) ? n : b + t;
        const double *c = rr + fo(t) - b, *e = ri + fo(t) - b;
        for (int m = m0; m <= m1; ++m) { /* (x + iy)(c - ie) at index m - b of row t */
          const size_t at = 4 * (size_t)((ptrdiff_t)fo(n) + m);
          const pair2 x0 = pair2_load(lr + at), x1 = pair2_load(lr + at + 2), y0 = pair2_load(li + at),
                      y1 = pair2_load(li + at + 2);
          const double cc = c[m], ee = e[m];
          r0 += x0 * cc + y0 * ee;
          r1 += x1 * cc + y1 * ee;
          i0 += y0 * cc - x0 * ee;
          i1 += y1 * cc - x1 * ee;
        }
      }
      add4(Lc, nc, sre(a, b), b != 0, r0, r1, i0, i1);
    }
}
#endif

/* Mp (order pp; nv expansions np reals apart) += Mc (order pc; nc apart)
 * moved by d = child - parent:
 * Mp_n^m = sum_{j,k} Mc_j^k conj(R_{n-j}^{m-k}(d)). */
static void m2m_orders(int pc, int pp, int nv, const double *Mc, size_t nc, const double d[3], double *Mp,
                       size_t np) {
#if defined(__GNUC__)
  if (nv == 4 && pc <= LANES_PMAX && pp <= LANES_PMAX) {
    m2m4(pc, pp, Mc, nc, d, Mp, np);
    return;
  }
#endif
  double rr[FULL(HF__LAP_PMAX)], ri[FULL(HF__LAP_PMAX)], mr[FULL(HF__LAP_PMAX)], mi[FULL(HF__LAP_PMAX)];
  regular(pp, d, rr, ri);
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

void hf__lap_m2m(int p, int nv, const double *Mc, const double d[3], double *Mp) {
  m2m_orders(p, p, nv, Mc, FULL(p), d, Mp, FULL(p));
}

/* Lt (order pl) += M2L of M (order pm) with the irregular table of d (order
 * >= pm + pl): L_n^m = (-1)^n sum_{j,k} M_j^k I_{j+n}^{k+m}(d). flip: the
 * table is of -d (I_N(-d) = (-1)^N I_N(d)), i.e. the term of j gets (-1)^j
 * and the sign (-1)^n cancels. The nv expansions of M and Lt are ms and ls
 * reals apart (the first orders of a longer expansion are a prefix of it). */
static void m2l_table(int pm, int pl, int nv, const double *M, size_t ms, const double *ir, const double *ii,
                      int flip, double *Lt, size_t ls) {
  double mr[FULL(HF__LAP_PMAX)], mi[FULL(HF__LAP_PMAX)];
  for (int v = 0; v < nv; ++v) {
    unpack(pm, M + (size_t)v * ms, mr, mi);
    double *out = Lt + (size_t)v * ls;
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
  m2l_table(pm, pl, nv, M, FULL(pm), ir, ii, 0, Lt, FULL(pl));
}

/* ---- M2L by rotation (O(p^3)) ----
 * With the balanced harmonics X^_n^m = X_n^m / c_nm for I, X_n^m c_nm for
 * R (c_nm = sqrt((n-m)! (n+m)!)), a rotation about y mixes each degree by
 * the Wigner matrix: I^_n^m(R_y(b) x) = sum_m' d^n_{m m'}(b) I^_n^m'(x). In the
 * frame x' = R_y(-t) R_z(-f) x (t, f the polar angles of d), d is r z^, where
 * the translation is diagonal in m: I_N^K(r z^) = N!/r^{N+1} delta_K0. So
 *   M^'_n^m' = sum_m d^n_{m m'}(t) e^{imf} M^_n^m,
 *   L'_n^m = (-1)^(n+m) conj(sum_j M'_j^m (j+n)!/r^{j+n+1}),
 *   L^_n^m' = e^{im'f} sum_m d^n_{m' m}(t) L^'_n^m,
 * and d^n_{m m'} (m' >= 0, all m) comes from the degree recurrence
 *   d^j = j(2j-1)/sqrt((j^2-m^2)(j^2-m'^2)) [(cos t - m m'/(j(j-1))) d^{j-1}
 *         - sqrt(((j-1)^2-m^2)((j-1)^2-m'^2))/((j-1)(2j-1)) d^{j-2}]
 * started at j0 = max(|m|, m') by the one-term closed forms; the coefficients
 * depend on (j, m, m') only and are tabulated once. */

/* entries of the tables of degrees < n: sum_{k<n} (2k+1)(k+1) */
static inline size_t roff(int n) { return (size_t)n * (size_t)(n + 1) * (size_t)(4 * n - 1) / 6; }
static inline size_t ridx(int n, int m, int mp) { return roff(n) + (size_t)(m + n) * (size_t)(n + 1) + (size_t)mp; }

typedef struct rotab {
  int q;
  double *ra, *rb, *rc, *st; /* recurrence coefficients at (j, m, m'); start values at (j0, m, m') */
  double *cf;                /* c_nm at n^2 + n + m, m >= 0 */
  signed char *ec, *es;      /* powers of cos(t/2), sin(t/2) of the start values, at (j0, m, m') */
} rotab;

static size_t rotab_doubles(int q) { return 4 * roff(q + 1) + FULL(q) + roff(q + 1) / 4 + 1; }

/* Tables for orders <= q in mem (rotab_doubles(q) doubles). */
static void rotab_init(rotab *t, int q, double *mem) {
  const size_t ne = roff(q + 1);
  t->q = q;
  t->ra = mem;
  t->rb = mem + ne;
  t->rc = mem + 2 * ne;
  t->st = mem + 3 * ne;
  t->cf = mem + 4 * ne;
  t->ec = (signed char *)(t->cf + FULL(q));
  t->es = t->ec + ne;
  double fact[2 * HF__LAP_PMAX + 1];
  fact[0] = 1.0;
  for (int k = 1; k <= 2 * q; ++k) fact[k] = fact[k - 1] * k;
  for (int n = 0; n <= q; ++n)
    for (int m = 0; m <= n; ++m) t->cf[fo(n) + (size_t)m] = sqrt(fact[n - m] * fact[n + m]);
  for (int mp = 0; mp <= q; ++mp)
    for (int m = -q; m <= q; ++m) {
      const int am = m < 0 ? -m : m, j0 = am > mp ? am : mp;
      double sg = 1.0, b;
      int ec, es;
      if (m >= mp) { /* j0 = m */
        sg = ((j0 - mp) & 1) ? -1.0 : 1.0;
        b = fact[2 * j0] / (fact[j0 + mp] * fact[j0 - mp]);
        ec = j0 + mp;
        es = j0 - mp;
      } else if (mp > am) { /* j0 = m' */
        b = fact[2 * j0] / (fact[j0 + m] * fact[j0 - m]);
        ec = j0 + m;
        es = j0 - m;
      } else { /* j0 = -m */
        b = fact[2 * j0] / (fact[j0 - mp] * fact[j0 + mp]);
        ec = j0 - mp;
        es = j0 + mp;
      }
      const size_t i0 = ridx(j0, m, mp);
      t->st[i0] = sg * sqrt(b);
      t->ec[i0] = (signed char)ec;
      t->es[i0] = (signed char)es;
      for (int j = j0 + 1; j <= q; ++j) {
        const size_t i = ridx(j, m, mp);
        const double jj = j, m2 = (double)m * m, mp2 = (double)mp * mp;
        t->ra[i] = jj * (2 * jj - 1) / sqrt((jj * jj - m2) * (jj * jj - mp2));
        t->rc[i] = (m && mp) ? (double)m * mp / (jj * (jj - 1)) : 0.0;
        t->rb[i] = j >= j0 + 2 ? sqrt(((jj - 1) * (jj - 1) - m2) * ((jj - 1) * (jj - 1) - mp2)) / ((jj - 1) * (2 * jj - 1)) : 0.0;
      }
    }
}

/* The rotations below act on expansions of real fields (X_n^-m =
 * (-1)^m conj(X_n^m)), so their sums over m in [-n, n] fold onto m in
 * [0, n]: with the Wigner table D(n, m, m') of the direction,
 * P(n, m', m) = D(n, m, m') + (-1)^m D(n, -m, m') multiplies the real parts,
 * Q(n, m', m) = D(n, m, m') - (-1)^m D(n, -m, m') the imaginary ones (both
 * D(n, 0, m') at m = 0); half the products, and m innermost. */
static inline size_t pqo(int n) { return (size_t)n * (size_t)(n + 1) * (size_t)(2 * n + 1) / 6; }
static size_t pq_doubles(int q) { return 2 * pqo(q + 1); }

/* The geometry of d for orders <= q: the folded Wigner tables P, Q (Q at
 * P + pqo(t->q + 1), its place set by the tables' order), e^{imf} (m <= q)
 * and g_N = N!/r^{N+1} (N <= ng). D(j, m, m') and D(j, -m, m') start at the
 * same degree and follow recurrences with the same coefficients but for the
 * sign of rc: they run side by side (two independent chains). */
static void rot_geometry(const rotab *t, int q, const double d[3], double *P, double *er, double *ei, double *g,
                         int ng) {
  double *Q = P + pqo(t->q + 1);
  const double rho = sqrt(d[0] * d[0] + d[1] * d[1]), r = sqrt(rho * rho + d[2] * d[2]);
  double c, s; /* cos(t/2), sin(t/2), accurately at both poles */
  if (d[2] >= 0.0) {
    c = sqrt(0.5 * (1.0 + d[2] / r));
    s = rho / (2.0 * r * c);
  } else {
    s = sqrt(0.5 * (1.0 - d[2] / r));
    c = rho / (2.0 * r * s);
  }
  const double ct = d[2] / r, ux = rho > 0.0 ? d[0] / rho : 1.0, uy = rho > 0.0 ? d[1] / rho : 0.0;
  er[0] = 1.0;
  ei[0] = 0.0;
  for (int m = 1; m <= q; ++m) {
    er[m] = er[m - 1] * ux - ei[m - 1] * uy;
    ei[m] = er[m - 1] * uy + ei[m - 1] * ux;
  }
  g[0] = 1.0 / r;
  for (int N = 1; N <= ng; ++N) g[N] = g[N - 1] * N / r;
  double pc[2 * HF__LAP_PMAX + 1], psn[2 * HF__LAP_PMAX + 1];
  pc[0] = psn[0] = 1.0;
  for (int k = 1; k <= 2 * q; ++k) {
    pc[k] = pc[k - 1] * c;
    psn[k] = psn[k - 1] * s;
  }
  for (int mp = 0; mp <= q; ++mp) {
    { /* m = 0 */
      const size_t i0 = ridx(mp, 0, mp);
      double d2 = 0.0, d1 = t->st[i0] * pc[t->ec[i0]] * psn[t->es[i0]];
      P[pqo(mp) + (size_t)mp * (size_t)(mp + 1)] = Q[pqo(mp) + (size_t)mp * (size_t)(mp + 1)] = d1;
      for (int j = mp + 1; j <= q; ++j) {
        const size_t i = ridx(j, 0, mp), o = pqo(j) + (size_t)mp * (size_t)(j + 1);
        const double dj = t->ra[i] * ((ct - t->rc[i]) * d1 - t->rb[i] * d2);
        P[o] = Q[o] = dj;
        d2 = d1;
        d1 = dj;
      }
    }
    for (int m = 1; m <= q; ++m) {
      const int j0 = m > mp ? m : mp;
      const double sg = (m & 1) ? -1.0 : 1.0;
      const size_t ip = ridx(j0, m, mp), im = ridx(j0, -m, mp);
      double a2 = 0.0, a1 = t->st[ip] * pc[t->ec[ip]] * psn[t->es[ip]];
      double b2 = 0.0, b1 = sg * t->st[im] * pc[t->ec[im]] * psn[t->es[im]]; /* (-1)^m D(j, -m, m') */
      size_t o = pqo(j0) + (size_t)mp * (size_t)(j0 + 1) + (size_t)m;
      P[o] = a1 + b1;
      Q[o] = a1 - b1;
      for (int j = j0 + 1; j <= q; ++j) { /* at -m: the same ra, rb and -rc (exactly) */
        const size_t i = ridx(j, m, mp);
        const double ra = t->ra[i], rb = t->rb[i], rc = t->rc[i];
        const double aj = ra * ((ct - rc) * a1 - rb * a2);
        const double bj = ra * ((ct + rc) * b1 - rb * b2);
        o = pqo(j) + (size_t)mp * (size_t)(j + 1) + (size_t)m;
        P[o] = aj + bj;
        Q[o] = aj - bj;
        a2 = a1;
        a1 = aj;
        b2 = b1;
        b1 = bj;
      }
    }
  }
}

/* Lt (order pl) += M2L of M (order pm; pm, pl <= the geometry's order) along
 * d, or along -d (flip: the reverse direction of the same pair), for nb <= VB
 * expansions of M (ms reals apart) into Lt (ls apart) at once, v innermost
 * (each Wigner and translation factor is loaded once for all of them);
 * w holds rot_block_doubles(t->q) doubles. */
#define VB 4

/* s = sum_{m < k} a[m] x[m VB + (0..3)] and t = sum_{m < k} b[m] y[m VB +
 * (0..3)] in one loop (four independent chains of additions, not two) */
static inline void dot4x2(int k, const double *restrict a, const double *restrict x, const double *restrict b,
                          const double *restrict y, double *restrict s, double *restrict t) {
#if defined(__GNUC__)
  pair2 s0 = {0.0, 0.0}, s1 = s0, t0 = s0, t1 = s0, u0 = s0, u1 = s0, w0 = s0, w1 = s0;
  int m = 0;
  for (; m + 1 < k; m += 2, x += 2 * VB, y += 2 * VB) {
    s0 += a[m] * pair2_load(x);
    s1 += a[m] * pair2_load(x + 2);
    t0 += b[m] * pair2_load(y);
    t1 += b[m] * pair2_load(y + 2);
    u0 += a[m + 1] * pair2_load(x + VB);
    u1 += a[m + 1] * pair2_load(x + VB + 2);
    w0 += b[m + 1] * pair2_load(y + VB);
    w1 += b[m + 1] * pair2_load(y + VB + 2);
  }
  if (m < k) {
    s0 += a[m] * pair2_load(x);
    s1 += a[m] * pair2_load(x + 2);
    t0 += b[m] * pair2_load(y);
    t1 += b[m] * pair2_load(y + 2);
  }
  pair2_store(s, s0 + u0);
  pair2_store(s + 2, s1 + u1);
  pair2_store(t, t0 + w0);
  pair2_store(t + 2, t1 + w1);
#else
  for (int v = 0; v < VB; ++v) s[v] = t[v] = 0.0;
  for (int m = 0; m < k; ++m, x += VB, y += VB)
    for (int v = 0; v < VB; ++v) {
      s[v] += a[m] * x[v];
      t[v] += b[m] * y[v];
    }
#endif
}

/* The translation along the axis at (n, m): sr, si = sum_{j = m..pm} g[j + n]
 * ((-1)^j if flip) y_j^m. */
static inline void translate4(int m, int pm, int n, const double *g, int flip, const double *restrict yr,
                              const double *restrict yi, double *restrict sr, double *restrict si) {
#if defined(__GNUC__)
  pair2 r0 = {0.0, 0.0}, r1 = r0, i0 = r0, i1 = r0;
  for (int j = m; j <= pm; ++j) {
    const double c = (flip && (j & 1)) ? -g[j + n] : g[j + n];
    const size_t o = (fo(j) + (size_t)m) * VB;
    r0 += c * pair2_load(yr + o);
    r1 += c * pair2_load(yr + o + 2);
    i0 += c * pair2_load(yi + o);
    i1 += c * pair2_load(yi + o + 2);
  }
  pair2_store(sr, r0);
  pair2_store(sr + 2, r1);
  pair2_store(si, i0);
  pair2_store(si + 2, i1);
#else
  for (int v = 0; v < VB; ++v) sr[v] = si[v] = 0.0;
  for (int j = m; j <= pm; ++j) {
    const double c = (flip && (j & 1)) ? -g[j + n] : g[j + n];
    const size_t o = (fo(j) + (size_t)m) * VB;
    for (int v = 0; v < VB; ++v) {
      sr[v] += c * yr[o + (size_t)v];
      si[v] += c * yi[o + (size_t)v];
    }
  }
#endif
}

static size_t rot_block_doubles(int q) { return (size_t)VB * (6 * FULL(q) + 4 * (size_t)(2 * q + 2)); }

static void rot_m2l_block(const rotab *t, int pm, int pl, int nb, const double *M, size_t ms, const double *P,
                          const double *er, const double *ei, const double *g, int flip, double *Lt, size_t ls,
                          double *w) {
  const int q = t->q;
  const double *Q = P + pqo(q + 1); /* rot_geometry */
  double *xr = w, *xi = xr + VB * FULL(q), *yr = xi + VB * FULL(q), *yi = yr + VB * FULL(q);
  double *lr = yi + VB * FULL(q), *li = lr + VB * FULL(q), *xs = li + VB * FULL(q), *ys = xs + VB * (2 * q + 2);
  double *qr = ys + VB * (2 * q + 2), *qi = qr + VB * (2 * q + 2);
  const double *cf = t->cf;
  /* M^ e^{imf} for all m, v innermost (zero for v >= nb) */
  for (int n = 0; n <= pm; ++n) {
    const size_t o = fo(n);
    for (int v = 0; v < VB; ++v) {
      const double *a = M + (size_t)v * ms + (size_t)n * (size_t)n;
      for (int m = 0; m <= n; ++m) {
        double x = 0.0, y = 0.0;
        if (v < nb) {
          x = a[m ? 2 * m - 1 : 0] * cf[o + (size_t)m];
          y = m ? a[2 * m] * cf[o + (size_t)m] : 0.0;
        }
        /* times e^{imf} (m >= 0 only: m < 0 is in the folded P, Q) */
        xr[(o + (size_t)m) * VB + (size_t)v] = x * er[m] - y * ei[m];
        xi[(o + (size_t)m) * VB + (size_t)v] = x * ei[m] + y * er[m];
      }
    }
  }
  /* forward rotation into y (m' >= 0, divided by c); the sums over m in
   * registers */
  for (int n = 0; n <= pm; ++n) {
    const size_t o = fo(n);
    for (int mp = 0; mp <= n; ++mp) {
      double sr[VB], si[VB];
      const double *pr = P + pqo(n) + (size_t)mp * (size_t)(n + 1), *pi = Q + (pr - P);
      dot4x2(n + 1, pr, xr + o * VB, pi, xi + o * VB, sr, si);
      const double c = 1.0 / cf[o + (size_t)mp];
      for (int v = 0; v < VB; ++v) {
        yr[(o + (size_t)mp) * VB + (size_t)v] = c * sr[v];
        yi[(o + (size_t)mp) * VB + (size_t)v] = c * si[v];
      }
    }
  }
  /* translation along the axis, balanced: l (m >= 0) */
  for (int n = 0; n <= pl; ++n)
    for (int m = 0; m <= n; ++m) {
      double sr[VB], si[VB];
      translate4(m, pm, n, g, flip, yr, yi, sr, si);
      const double sg = (((flip ? m : n + m) & 1) ? -1.0 : 1.0) / cf[fo(n) + (size_t)m];
      for (int v = 0; v < VB; ++v) {
        lr[(fo(n) + (size_t)m) * VB + (size_t)v] = sg * sr[v];
        li[(fo(n) + (size_t)m) * VB + (size_t)v] = -sg * si[v];
      }
    }
  /* back rotation: (-1)^m L^'_m (m >= 0; the conjugates of m < 0 are in P,
   * Q), then the sums over m in registers as above */
  for (int n = 0; n <= pl; ++n) {
    const size_t o = fo(n);
    const int mt = n < pm ? n : pm;
    for (int m = 0; m <= mt; ++m) {
      const double sg = (m & 1) ? -1.0 : 1.0;
      const double *x = lr + (o + (size_t)m) * VB, *y = li + (o + (size_t)m) * VB;
      for (int v = 0; v < VB; ++v) {
        xs[m * VB + v] = sg * x[v];
        ys[m * VB + v] = sg * y[v];
      }
    }
    for (int mp = 0; mp <= n; ++mp) {
      double sr[VB], si[VB];
      const double *pr = P + pqo(n) + (size_t)mp * (size_t)(n + 1), *pi = Q + (pr - P);
      dot4x2(mt + 1, pr, xs, pi, ys, sr, si);
      for (int v = 0; v < VB; ++v) {
        qr[mp * VB + v] = sr[v];
        qi[mp * VB + v] = si[v];
      }
    }
    for (int v = 0; v < nb; ++v) {
      double *out = Lt + (size_t)v * ls;
      for (int mp = 0; mp <= n; ++mp) {
        const double sg = (mp & 1) ? -cf[o + (size_t)mp] : cf[o + (size_t)mp];
        const double x = sg * qr[mp * VB + v], y = sg * qi[mp * VB + v];
        out[sre(n, mp)] += x * er[mp] - y * ei[mp];
        if (mp) out[sre(n, mp) + 1] += x * ei[mp] + y * er[mp];
      }
    }
  }
}

/* nv expansions in blocks of VB */
static void rot_m2l_many(const rotab *t, int pm, int pl, int nv, const double *M, size_t ms, const double *P,
                         const double *er, const double *ei, const double *g, int flip, double *Lt, size_t ls,
                         double *w) {
  for (int v = 0; v < nv; v += VB)
    rot_m2l_block(t, pm, pl, nv - v < VB ? nv - v : VB, M + (size_t)v * ms, ms, P, er, ei, g, flip,
                  Lt + (size_t)v * ls, ls, w);
}

/* One scratch set of the rotation M2L for tables of order q: a pair's folded
 * Wigner tables, e^{imf}, N!/r^{N+1} and the translation work, in this order
 * from base (rot_scratch(q) doubles). */
typedef struct rot_ws {
  double *P, *er, *ei, *g, *w;
} rot_ws;

static size_t rot_scratch(int q) { return pq_doubles(q) + 4 * (size_t)(q + 1) + 2 + rot_block_doubles(q); }

static rot_ws rot_ws_at(double *base, int q) {
  rot_ws r;
  r.P = base;
  r.er = r.P + pq_doubles(q);
  r.ei = r.er + q + 1;
  r.g = r.ei + q + 1;
  r.w = r.g + 2 * q + 2;
  return r;
}

size_t hf__lap_rot_work(int p) { return rotab_doubles(p) + rot_scratch(p); }

void hf__lap_m2l_rot(int pm, int pl, int nv, const double *M, const double d[3], double *Lt, double *work) {
  const int q = pm > pl ? pm : pl;
  rotab t;
  rotab_init(&t, q, work);
  const rot_ws r = rot_ws_at(work + rotab_doubles(q), q);
  rot_geometry(&t, q, d, r.P, r.er, r.ei, r.g, pm + pl);
  rot_m2l_many(&t, pm, pl, nv, M, FULL(pm), r.P, r.er, r.ei, r.g, 0, Lt, FULL(pl), r.w);
}

/* Lc_a^b += sum_{n,m} Lp_n^m conj(R_{n-a}^{m-b}(d)); nv expansions np and nc
 * reals apart. */
static void l2l_orders(int pp, int pc, int nv, const double *Lp, size_t np, const double d[3], double *Lc,
                       size_t nc) {
#if defined(__GNUC__)
  if (nv == 4 && pc <= LANES_PMAX && pp <= LANES_PMAX) {
    l2l4(pp, pc, Lp, np, d, Lc, nc);
    return;
  }
#endif
  double rr[FULL(HF__LAP_PMAX)], ri[FULL(HF__LAP_PMAX)], lr[FULL(HF__LAP_PMAX)], li[FULL(HF__LAP_PMAX)];
  regular(pp, d, rr, ri);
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

void hf__lap_l2l(int pp, int pc, int nv, const double *Lp, const double d[3], double *Lc) {
  l2l_orders(pp, pc, nv, Lp, FULL(pp), d, Lc, FULL(pc));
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

/* ---- fast multipole method ----
 *
 * Nodes: a cell (id >= 0) holds >= 2 points; a point is the node -(i + 1)
 * (i its index), a "cell" of radius rad about itself that carries its own
 * expansions (the caller's source multipole of order ps, its target local of
 * order pt), so single points never need a translation by zero. A cell's
 * children (kids) are cells and points; a leaf cell's kids are its points. */
typedef ptrdiff_t node;

struct hf__fmm {
  char msg[256];
  int planned;
  size_t n;
  double rad, theta;
  int ps, pt, p, nv;
  size_t leaf;
  double *x;            /* 3n copy of the points */
  size_t *perm, *tmp;   /* build order of the points, partition buffer */
  size_t ncell;         /* cells (<= n - 1) */
  double *cc, *cr;      /* cell centres (3 per cell) and radii */
  size_t *kid0, *nkid;  /* kids of a cell: kids[kid0 .. kid0 + nkid) */
  unsigned char *lin;   /* cell has a local expansion (far field into it or an ancestor) */
  node *kids;
  size_t nkids, cap_n;  /* kids used; arrays sized for cap_n points */
  node root;
  size_t nfar, cap_far; /* far pairs (a, b), both directions */
  node *fa, *fb;
  double *ftr;          /* criterion ratio (r_a + r_b)/|c_a - c_b| of a far pair (its order at any p) */
  size_t nnear, cap_near;
  size_t *ni, *nj;
  size_t ncc, ncp, npp; /* far pairs cell-cell, cell-point, point-point */
  double *cm, *cl;      /* cell multipoles and locals, ncell x nv x ncoef(p) */
  size_t cap_work;
  double *ir, *ii;      /* irregular table of one pair */
  int rotate;           /* M2L by rotation (default) or direct */
  int rot_q;            /* order of the rotation tables (-1: none) */
  rotab tab;
  double *rmem;         /* rotation tables, then one scratch set a thread (rot_ws) */
  /* threads (hf__fmm_set_threads): the far pairs by target, the cells by depth */
  int threads, rot_threads;             /* asked for; scratch sets after the tables in rmem */
  size_t *in_start, *in_list;           /* target t's far terms: in_list[in_start[t] ..], 2 k + direction, k ascending */
  size_t *lvl_start, *lvl_cell, *depth; /* cells of depth l: lvl_cell[lvl_start[l] ..] */
  size_t nlvl, cap_start, cap_list, cap_lstart, cap_lcell, cap_depth;
};

static int fmm_fail(hf__fmm *f, int st, const char *what) {
  snprintf(f->msg, sizeof f->msg, "%s", what);
  return st;
}

int hf__fmm_create(hf__fmm **out) {
  if (!out) return HF_EINVAL;
  *out = calloc(1, sizeof **out);
  if (!*out) return HF_ENOMEM;
  (*out)->ir = malloc(2 * FULL(2 * HF__LAP_PMAX) * sizeof(double));
  if (!(*out)->ir) {
    free(*out);
    *out = NULL;
    return HF_ENOMEM;
  }
  (*out)->ii = (*out)->ir + FULL(2 * HF__LAP_PMAX);
  (*out)->rotate = 1;
  (*out)->rot_q = -1;
  (*out)->threads = 1;
  snprintf((*out)->msg, sizeof (*out)->msg, "no error");
  return HF_OK;
}

static void free_points(hf__fmm *f) {
  free(f->x);
  free(f->perm);
  free(f->tmp);
  free(f->cc);
  free(f->cr);
  free(f->kid0);
  free(f->nkid);
  free(f->lin);
  free(f->kids);
  f->x = f->cc = f->cr = NULL;
  f->perm = f->tmp = f->kid0 = f->nkid = NULL;
  f->lin = NULL;
  f->kids = NULL;
  f->cap_n = 0;
}

void hf__fmm_destroy(hf__fmm *f) {
  if (!f) return;
  free_points(f);
  free(f->fa);
  free(f->fb);
  free(f->ftr);
  free(f->ni);
  free(f->nj);
  free(f->cm);
  free(f->ir);
  free(f->rmem);
  free(f->in_start);
  free(f->in_list);
  free(f->lvl_start);
  free(f->lvl_cell);
  free(f->depth);
  free(f);
}

const char *hf__fmm_message(const hf__fmm *f) { return f ? f->msg : "no FMM handle"; }
size_t hf__fmm_near(const hf__fmm *f, const size_t **pi, const size_t **pj) {
  if (pi) *pi = f->ni;
  if (pj) *pj = f->nj;
  return f->planned ? f->nnear : 0;
}
size_t hf__fmm_m2l_count(const hf__fmm *f) { return f->planned ? 2 * f->nfar : 0; }
void hf__fmm_far_counts(const hf__fmm *f, size_t *cell_cell, size_t *cell_point, size_t *point_point) {
  *cell_cell = f->planned ? f->ncc : 0;
  *cell_point = f->planned ? f->ncp : 0;
  *point_point = f->planned ? f->npp : 0;
}
size_t hf__fmm_cells(const hf__fmm *f) { return f->planned ? f->ncell : 0; }
void hf__fmm_set_rotation(hf__fmm *f, int on) { f->rotate = on != 0; }


size_t hf__fmm_bytes(const hf__fmm *f) {
  if (!f) return 0;
  return sizeof *f + 2 * FULL(2 * HF__LAP_PMAX) * sizeof(double) +
         f->cap_n * (3 * sizeof(double) + 2 * sizeof(size_t) + 4 * sizeof(double) + 2 * sizeof(size_t) + 1 +
                     2 * sizeof(node)) +
         f->cap_far * (2 * sizeof(node) + sizeof(double)) +
         (f->rot_q >= 0 ? (rotab_doubles(f->rot_q) + (size_t)f->rot_threads * rot_scratch(f->rot_q)) * sizeof(double) : 0) +
         f->cap_near * 2 * sizeof(size_t) + f->cap_work * 2 * sizeof(double) + (f->cap_start + f->cap_list + f->cap_lstart + f->cap_lcell + f->cap_depth) * sizeof(size_t);
}

static inline int is_cell(node a) { return a >= 0; }
static inline size_t pidx(node a) { return (size_t)(-a - 1); }
static inline const double *centre(const hf__fmm *f, node a) {
  return is_cell(a) ? f->cc + 3 * (size_t)a : f->x + 3 * pidx(a);
}
static inline double radius(const hf__fmm *f, node a) { return is_cell(a) ? f->cr[a] : f->rad; }

#define MAX_DEPTH 128

/* The node of the points perm[first .. first + count). Cells take their
 * ids and kid slots before their children, so a child's id is larger than
 * its parent's. Splits halve the tight bounding box along the directions
 * longer than half its longest side (an octree for round clusters, a
 * quadtree for planar ones, a binary tree along a line). */
static node build(hf__fmm *f, size_t first, size_t count, int depth) {
  if (count == 1) return -(node)f->perm[first] - 1;
  const size_t *pp = f->perm + first;
  double lo[3], hi[3];
  for (int k = 0; k < 3; ++k) lo[k] = hi[k] = f->x[3 * pp[0] + k];
  for (size_t q = 1; q < count; ++q)
    for (int k = 0; k < 3; ++k) {
      const double v = f->x[3 * pp[q] + k];
      lo[k] = v < lo[k] ? v : lo[k];
      hi[k] = v > hi[k] ? v : hi[k];
    }
  const size_t c = f->ncell++;
  double *cen = f->cc + 3 * c, emax = 0.0, r2 = 0.0;
  for (int k = 0; k < 3; ++k) {
    cen[k] = 0.5 * (lo[k] + hi[k]);
    emax = fmax(emax, hi[k] - lo[k]);
  }
  for (size_t q = 0; q < count; ++q) {
    const double *y = f->x + 3 * pp[q];
    const double a = y[0] - cen[0], b = y[1] - cen[1], e = y[2] - cen[2];
    r2 = fmax(r2, a * a + b * b + e * e);
  }
  f->cr[c] = sqrt(r2) + f->rad;
  size_t cnt[8] = {0};
  int nonempty = 0;
  if (count > f->leaf && emax > 0.0 && depth < MAX_DEPTH) {
    for (size_t q = 0; q < count; ++q) {
      const double *y = f->x + 3 * pp[q];
      int code = 0;
      for (int k = 0; k < 3; ++k)
        if (hi[k] - lo[k] > 0.5 * emax && y[k] >= cen[k]) code |= 1 << k;
      f->tmp[first + q] = (size_t)code;
      cnt[code]++;
    }
    for (int o = 0; o < 8; ++o) nonempty += cnt[o] > 0;
  }
  if (nonempty < 2) { /* leaf: its points */
    f->kid0[c] = f->nkids;
    f->nkid[c] = count;
    for (size_t q = 0; q < count; ++q) f->kids[f->nkids++] = -(node)pp[q] - 1;
    return (node)c;
  }
  /* stable partition of the range by octant */
  size_t start[8], s = 0;
  for (int o = 0; o < 8; ++o) {
    start[o] = s;
    s += cnt[o];
  }
  size_t *buf = f->tmp + f->n; /* second half: the reordered indices */
  for (size_t q = 0; q < count; ++q) buf[start[f->tmp[first + q]]++] = pp[q];
  memcpy(f->perm + first, buf, count * sizeof *buf);
  f->kid0[c] = f->nkids;
  f->nkid[c] = (size_t)nonempty;
  f->nkids += (size_t)nonempty;
  size_t at = first, slot = f->kid0[c];
  for (int o = 0; o < 8; ++o) {
    if (!cnt[o]) continue;
    const node kid = build(f, at, cnt[o], depth + 1);
    f->kids[slot++] = kid;
    at += cnt[o];
  }
  return (node)c;
}

/* The order q <= p of a far pair of criterion ratio t = (r_a + r_b)/|c_a - c_b|
 * whose error t^(q+1) is within theta^(p+1) (p: the evaluation's order); at least the points'
 * orders max(ps, pt) (the local coefficients of degree n carry the truncation
 * error of the multipole at q amplified ~ binomial(q + n, n)). */
static int pair_order(const hf__fmm *f, double t, int p) {
  const int qmin = f->ps > f->pt ? f->ps : f->pt;
  if (!(t > 0.0)) return qmin;
  if (t >= f->theta) return p;
  const double q = ceil((p + 1) * log(f->theta) / log(t) - 1e-9) - 1.0;
  return q < qmin ? qmin : (q > p ? p : (int)q);
}

static int push_far(hf__fmm *f, node a, node b, double t) {
  if (f->nfar == f->cap_far) {
    const size_t cap = f->cap_far ? 2 * f->cap_far : 1024;
    node *na = realloc(f->fa, cap * sizeof *na);
    if (!na) return HF_ENOMEM;
    f->fa = na;
    node *nb = realloc(f->fb, cap * sizeof *nb);
    if (!nb) return HF_ENOMEM;
    f->fb = nb;
    double *no = realloc(f->ftr, cap * sizeof *no);
    if (!no) return HF_ENOMEM;
    f->ftr = no;
    f->cap_far = cap;
  }
  /* a cell-point pair keeps the cell first */
  if (!is_cell(a) && is_cell(b)) {
    const node w = a;
    a = b;
    b = w;
  }
  f->fa[f->nfar] = a;
  f->ftr[f->nfar] = t;
  f->fb[f->nfar++] = b;
  if (is_cell(b)) f->ncc++;
  else if (is_cell(a)) f->ncp++;
  else f->npp++;
  return HF_OK;
}

static int push_near(hf__fmm *f, size_t i, size_t j) {
  if (f->nnear == f->cap_near) {
    const size_t cap = f->cap_near ? 2 * f->cap_near : 1024;
    size_t *na = realloc(f->ni, cap * sizeof *na);
    if (!na) return HF_ENOMEM;
    f->ni = na;
    size_t *nb = realloc(f->nj, cap * sizeof *nb);
    if (!nb) return HF_ENOMEM;
    f->nj = nb;
    f->cap_near = cap;
  }
  f->ni[f->nnear] = i < j ? i : j;
  f->nj[f->nnear++] = i < j ? j : i;
  return HF_OK;
}

/* A point, or a leaf (a cell of at most leaf points, all its children). */
static int small_node(const hf__fmm *f, node a) {
  if (!is_cell(a)) return 1;
  if (f->nkid[a] > f->leaf) return 0;
  for (size_t k = 0; k < f->nkid[a]; ++k)
    if (is_cell(f->kids[f->kid0[a] + k])) return 0;
  return 1;
}

/* The points of a small node: itself, or a leaf's children. */
static size_t node_points(const hf__fmm *f, node a, const node **pts, node *one) {
  if (!is_cell(a)) {
    *one = a;
    *pts = one;
    return 1;
  }
  *pts = f->kids + f->kid0[a];
  return f->nkid[a];
}

/* Every point pair of two small nodes is near. */
static int push_all(hf__fmm *f, node a, node b) {
  const node *pa, *pb;
  node oa, ob;
  const size_t na = node_points(f, a, &pa, &oa), nb = node_points(f, b, &pb, &ob);
  for (size_t k = 0; k < na; ++k)
    for (size_t l = 0; l < nb; ++l) {
      const int st = push_near(f, pidx(pa[k]), pidx(pb[l]));
      if (st) return st;
    }
  return HF_OK;
}

/* Dual tree traversal of two disjoint nodes: accept them by the MAC, or,
 * when both are small (points or leaves), record all their point pairs as
 * near (the caller's exact pair action is cheaper than translations between
 * a few points), or split the larger cell. */
static int interact(hf__fmm *f, node a, node b) {
  const double *ca = centre(f, a), *cb = centre(f, b), ra = radius(f, a), rb = radius(f, b);
  const double dx = ca[0] - cb[0], dy = ca[1] - cb[1], dz = ca[2] - cb[2], D = sqrt(dx * dx + dy * dy + dz * dz);
  if (D > 0.0 && ra + rb <= f->theta * D) return push_far(f, a, b, (ra + rb) / D);
  if (small_node(f, a) && small_node(f, b)) return push_all(f, a, b);
  if (is_cell(a) && (!is_cell(b) || ra >= rb)) {
    for (size_t k = 0; k < f->nkid[a]; ++k) {
      const int st = interact(f, f->kids[f->kid0[a] + k], b);
      if (st) return st;
    }
  } else {
    for (size_t k = 0; k < f->nkid[b]; ++k) {
      const int st = interact(f, a, f->kids[f->kid0[b] + k]);
      if (st) return st;
    }
  }
  return HF_OK;
}

/* All pairs within one node (a leaf's: near). */
static int self(hf__fmm *f, node a) {
  if (!is_cell(a)) return HF_OK;
  if (small_node(f, a)) {
    const size_t k0 = f->kid0[a], nk = f->nkid[a];
    for (size_t k = 0; k < nk; ++k)
      for (size_t l = k + 1; l < nk; ++l) {
        const int st = push_near(f, pidx(f->kids[k0 + k]), pidx(f->kids[k0 + l]));
        if (st) return st;
      }
    return HF_OK;
  }
  const size_t k0 = f->kid0[a], nk = f->nkid[a];
  for (size_t k = 0; k < nk; ++k) {
    int st = self(f, f->kids[k0 + k]);
    if (st) return st;
    for (size_t l = k + 1; l < nk; ++l)
      if ((st = interact(f, f->kids[k0 + k], f->kids[k0 + l]))) return st;
  }
  return HF_OK;
}

static int cmp_pair(const void *a, const void *b) {
  const size_t *x = a, *y = b;
  if (x[0] != y[0]) return x[0] < y[0] ? -1 : 1;
  return (x[1] > y[1]) - (x[1] < y[1]);
}

/* Sort the near pairs by (i, j) (through an interleaved copy in tmp's room
 * when it fits, else a temporary). */
static int sort_near(hf__fmm *f) {
  if (f->nnear < 2) return HF_OK;
  size_t *iv = malloc(2 * f->nnear * sizeof *iv);
  if (!iv) return HF_ENOMEM;
  for (size_t k = 0; k < f->nnear; ++k) {
    iv[2 * k] = f->ni[k];
    iv[2 * k + 1] = f->nj[k];
  }
  qsort(iv, f->nnear, 2 * sizeof *iv, cmp_pair);
  for (size_t k = 0; k < f->nnear; ++k) {
    f->ni[k] = iv[2 * k];
    f->nj[k] = iv[2 * k + 1];
  }
  free(iv);
  return HF_OK;
}

static int grow_points(hf__fmm *f, size_t n) {
  if (n <= f->cap_n) return HF_OK;
  free_points(f);
  f->x = malloc(3 * n * sizeof *f->x);
  f->perm = malloc(n * sizeof *f->perm);
  f->tmp = malloc(2 * n * sizeof *f->tmp);
  f->cc = malloc(3 * n * sizeof *f->cc);
  f->cr = malloc(n * sizeof *f->cr);
  f->kid0 = malloc(n * sizeof *f->kid0);
  f->nkid = malloc(n * sizeof *f->nkid);
  f->lin = malloc(n);
  f->kids = malloc(2 * n * sizeof *f->kids);
  if (!f->x || !f->perm || !f->tmp || !f->cc || !f->cr || !f->kid0 || !f->nkid || !f->lin || !f->kids) {
    free_points(f);
    return HF_ENOMEM;
  }
  f->cap_n = n;
  return HF_OK;
}

/* Thread t's rotation scratch (after the tables in rmem). */
static rot_ws scratch_of(const hf__fmm *f, int t) {
  return rot_ws_at(f->rmem + rotab_doubles(f->rot_q) + (size_t)t * rot_scratch(f->rot_q), f->rot_q);
}

/* Rotation tables for every order up to p and scratch for nth threads. */
static int rot_alloc(hf__fmm *f, int p, int nth) {
  if (p <= f->rot_q && nth <= f->rot_threads) return HF_OK;
  const int q = p > f->rot_q ? p : f->rot_q, t = nth > f->rot_threads ? nth : f->rot_threads;
  double *mem = malloc((rotab_doubles(q) + (size_t)t * rot_scratch(q)) * sizeof *mem);
  if (!mem) return HF_ENOMEM;
  free(f->rmem);
  f->rmem = mem;
  f->rot_q = q;
  f->rot_threads = t;
  rotab_init(&f->tab, q, f->rmem);
  return HF_OK;
}

static int grow_sz(size_t **p, size_t *cap, size_t want) {
  if (want <= *cap) return HF_OK;
  size_t *q = realloc(*p, want * sizeof *q);
  if (!q) return HF_ENOMEM;
  *p = q;
  *cap = want;
  return HF_OK;
}

/* Target index of a node: cells first, then points. */
static size_t target_of(const hf__fmm *f, node a) { return is_cell(a) ? (size_t)a : f->ncell + pidx(a); }

/* The lists a threaded evaluation works from: every far pair's two terms by
 * target (a counting sort: each target's terms in ascending pair order, the
 * order in which the serial loop adds them), and the cells by depth (parents
 * before their kids). */
static int plan_threads(hf__fmm *f) {
  const size_t nt = f->ncell + f->n;
  if (grow_sz(&f->in_start, &f->cap_start, nt + 1) || grow_sz(&f->in_list, &f->cap_list, 2 * f->nfar + 1) ||
      grow_sz(&f->lvl_start, &f->cap_lstart, f->ncell + 2) || grow_sz(&f->lvl_cell, &f->cap_lcell, f->ncell + 1) ||
      grow_sz(&f->depth, &f->cap_depth, f->ncell + 1))
    return HF_ENOMEM;
  size_t *st = f->in_start;
  memset(st, 0, (nt + 1) * sizeof *st);
  for (size_t k = 0; k < f->nfar; ++k) {
    st[target_of(f, f->fb[k]) + 1]++;
    st[target_of(f, f->fa[k]) + 1]++;
  }
  for (size_t t = 0; t < nt; ++t) st[t + 1] += st[t];
  for (size_t k = 0; k < f->nfar; ++k) { /* fill with st[t] as the cursor, then shift back */
    f->in_list[st[target_of(f, f->fb[k])]++] = 2 * k;     /* a's multipole into b */
    f->in_list[st[target_of(f, f->fa[k])]++] = 2 * k + 1; /* b's into a */
  }
  for (size_t t = nt; t > 0; --t) st[t] = st[t - 1];
  st[0] = 0;
  /* depths: a parent's id is below its kids' */
  size_t maxd = 0;
  if (f->ncell) f->depth[0] = 0;
  for (size_t c = 0; c < f->ncell; ++c)
    for (size_t k = 0; k < f->nkid[c]; ++k) {
      const node kid = f->kids[f->kid0[c] + k];
      if (is_cell(kid)) {
        f->depth[kid] = f->depth[c] + 1;
        maxd = f->depth[kid] > maxd ? f->depth[kid] : maxd;
      }
    }
  f->nlvl = f->ncell ? maxd + 1 : 0;
  memset(f->lvl_start, 0, (f->nlvl + 1) * sizeof *f->lvl_start);
  for (size_t c = 0; c < f->ncell; ++c) f->lvl_start[f->depth[c] + 1]++;
  for (size_t l = 0; l < f->nlvl; ++l) f->lvl_start[l + 1] += f->lvl_start[l];
  for (size_t c = 0; c < f->ncell; ++c) f->lvl_cell[f->lvl_start[f->depth[c]]++] = c;
  for (size_t l = f->nlvl; l > 0; --l) f->lvl_start[l] = f->lvl_start[l - 1];
  if (f->nlvl) f->lvl_start[0] = 0;
  return HF_OK;
}

int hf__fmm_set_threads(hf__fmm *f, int threads) {
  if (!f || threads < 1) return HF_EINVAL;
  if (f->rot_q >= 0 && rot_alloc(f, f->rot_q, threads)) return fmm_fail(f, HF_ENOMEM, "fmm: out of memory for the thread scratch");
  f->threads = threads;
  return HF_OK;
}

int hf__fmm_plan(hf__fmm *f, size_t n, const double *x, double rad, int ps, int pt, int p, double theta, int nv,
                 size_t leaf) {
  if (!f) return HF_EINVAL;
  f->planned = 0;
  if (n > 0 && !x) return fmm_fail(f, HF_EINVAL, "fmm plan: points are NULL");
  if (!(theta > 0.0 && theta < 1.0)) return fmm_fail(f, HF_EINVAL, "fmm plan: theta must be in (0, 1)");
  if (ps < 0 || pt < 0) return fmm_fail(f, HF_EINVAL, "fmm plan: negative source or target order");
  if (p < ps || p < pt || p > HF__LAP_PMAX) return fmm_fail(f, HF_EINVAL, "fmm plan: order p must be in [max(ps, pt), HF__LAP_PMAX]");
  if (nv < 1) return fmm_fail(f, HF_EINVAL, "fmm plan: nv must be >= 1");
  if (leaf < 1) return fmm_fail(f, HF_EINVAL, "fmm plan: leaf must be >= 1");
  if (!(rad >= 0.0 && rad < INFINITY)) return fmm_fail(f, HF_EINVAL, "fmm plan: rad must be finite and >= 0");
  for (size_t i = 0; i < 3 * n; ++i)
    if (!isfinite(x[i])) {
      snprintf(f->msg, sizeof f->msg, "fmm plan: non-finite coordinate of point %zu", i / 3);
      return HF_EINVAL;
    }
  if (grow_points(f, n)) return fmm_fail(f, HF_ENOMEM, "fmm plan: out of memory for the tree");
  f->n = n;
  f->rad = rad;
  f->theta = theta;
  f->ps = ps;
  f->pt = pt;
  f->p = p;
  f->nv = nv;
  f->leaf = leaf;
  f->ncell = f->nkids = f->nfar = f->nnear = f->ncc = f->ncp = f->npp = 0;
  if (n) memcpy(f->x, x, 3 * n * sizeof *x);
  for (size_t i = 0; i < n; ++i) f->perm[i] = i;
  f->root = n ? build(f, 0, n, 0) : -1;
  if (n && (self(f, f->root) || sort_near(f))) return fmm_fail(f, HF_ENOMEM, "fmm plan: out of memory for the lists");
  /* cells with a local expansion: a far pair into them or an ancestor with one */
  if (f->ncell) memset(f->lin, 0, f->ncell);
  for (size_t k = 0; k < f->nfar; ++k) {
    if (is_cell(f->fa[k])) f->lin[f->fa[k]] = 1;
    if (is_cell(f->fb[k])) f->lin[f->fb[k]] = 1;
  }
  for (size_t c = 0; c < f->ncell; ++c)
    if (f->lin[c])
      for (size_t k = 0; k < f->nkid[c]; ++k)
        if (is_cell(f->kids[f->kid0[c] + k])) f->lin[f->kids[f->kid0[c] + k]] = 1;
  const size_t work = f->ncell * (size_t)nv * FULL(p);
  if (work > f->cap_work) {
    free(f->cm);
    f->cm = malloc(2 * work * sizeof *f->cm);
    f->cap_work = f->cm ? work : 0;
    if (!f->cm) return fmm_fail(f, HF_ENOMEM, "fmm plan: out of memory for the cell expansions");
  }
  f->cl = f->cm + work;
  if (rot_alloc(f, p, f->threads)) return fmm_fail(f, HF_ENOMEM, "fmm plan: out of memory for the rotation tables");
  if (plan_threads(f)) return fmm_fail(f, HF_ENOMEM, "fmm plan: out of memory for the thread lists");
  f->planned = 1;
  snprintf(f->msg, sizeof f->msg, "no error");
  return HF_OK;
}

int hf__fmm_eval(hf__fmm *f, const double *src, double *tgt) { return hf__fmm_eval_order(f, src, tgt, f->p); }

/* The two sides of far pair k at evaluation order p: a's multipole into b's
 * local (Ma order ma, ms apart -> Lb order lb) and b's into a's. */
typedef struct far_terms {
  const double *Ma, *Mb;
  double *La, *Lb;
  int ma, mb, la, lb, qq, ng;
  size_t sma, smb, sla, slb;
  double d[3];
} far_terms;

static void far_pair(const hf__fmm *f, size_t k, int p, const double *src, double *tgt, far_terms *o) {
  const int ps = f->ps, pt = f->pt, nv = f->nv;
  const size_t ns1 = FULL(ps), nt1 = FULL(pt), nc1 = FULL(f->p), ns = nv * ns1, nt = nv * nt1, nc = nv * nc1;
  const node a = f->fa[k], b = f->fb[k];
  const int q = pair_order(f, f->ftr[k], p);
  const double *ca = centre(f, a), *cb = centre(f, b);
  for (int c = 0; c < 3; ++c) o->d[c] = cb[c] - ca[c];
  if (is_cell(b)) {
    o->Ma = f->cm + (size_t)a * nc, o->Mb = f->cm + (size_t)b * nc, o->La = f->cl + (size_t)a * nc,
    o->Lb = f->cl + (size_t)b * nc;
    o->ma = o->mb = o->la = o->lb = q;
    o->sma = o->smb = o->sla = o->slb = nc1;
  } else if (is_cell(a)) {
    const size_t j = pidx(b);
    o->Ma = f->cm + (size_t)a * nc, o->La = f->cl + (size_t)a * nc, o->Mb = src + j * ns, o->Lb = tgt + j * nt;
    o->ma = o->la = q, o->mb = ps, o->lb = pt;
    o->sma = o->sla = nc1, o->smb = ns1, o->slb = nt1;
  } else {
    const size_t i = pidx(a), j = pidx(b);
    o->Ma = src + i * ns, o->Mb = src + j * ns, o->La = tgt + i * nt, o->Lb = tgt + j * nt;
    o->ma = o->mb = ps, o->la = o->lb = pt;
    o->sma = o->smb = ns1, o->sla = o->slb = nt1;
  }
  o->ng = (o->ma + o->lb > o->mb + o->la) ? o->ma + o->lb : o->mb + o->la;
  int qq = o->ma > o->mb ? o->ma : o->mb;
  qq = qq > o->la ? qq : o->la;
  o->qq = qq > o->lb ? qq : o->lb;
}

static void upward_cell(const hf__fmm *f, size_t c, int p, const double *src) {
  const int ps = f->ps, nv = f->nv;
  const size_t ns1 = FULL(ps), nc1 = FULL(f->p), ns = nv * ns1, nc = nv * nc1;
  const double *cen = f->cc + 3 * c;
  for (size_t k = 0; k < f->nkid[c]; ++k) {
    const node kid = f->kids[f->kid0[c] + k];
    const double *kc = centre(f, kid), d[3] = {kc[0] - cen[0], kc[1] - cen[1], kc[2] - cen[2]};
    if (is_cell(kid)) m2m_orders(p, p, nv, f->cm + (size_t)kid * nc, nc1, d, f->cm + c * nc, nc1);
    else m2m_orders(ps, p, nv, src + pidx(kid) * ns, ns1, d, f->cm + c * nc, nc1);
  }
}

static void downward_cell(const hf__fmm *f, size_t c, int p, double *tgt) {
  if (!f->lin[c]) return;
  const int pt = f->pt, nv = f->nv;
  const size_t nt1 = FULL(pt), nc1 = FULL(f->p), nt = nv * nt1, nc = nv * nc1;
  const double *cen = f->cc + 3 * c;
  for (size_t k = 0; k < f->nkid[c]; ++k) {
    const node kid = f->kids[f->kid0[c] + k];
    const double *kc = centre(f, kid), d[3] = {kc[0] - cen[0], kc[1] - cen[1], kc[2] - cen[2]};
    if (is_cell(kid)) l2l_orders(p, p, nv, f->cl + c * nc, nc1, d, f->cl + (size_t)kid * nc, nc1);
    else l2l_orders(p, pt, nv, f->cl + c * nc, nc1, d, tgt + pidx(kid) * nt, nt1);
  }
}

#ifdef _OPENMP
/* The threaded evaluation: the upward pass level by level (deepest first),
 * the far terms target by target, each target's terms in ascending pair
 * order, the downward pass level by level (top first). Every expansion
 * receives the same terms in the same order as in the serial evaluation,
 * each computed by the same arithmetic (a pair's geometry is a function of
 * its d and orders alone): the same bits on any number of threads. */
static void eval_threaded(hf__fmm *f, const double *src, double *tgt, int p, int nth) {
  const int nv = f->nv;
  const size_t ntg = f->ncell + f->n;
  for (size_t l = f->nlvl; l-- > 0;) {
    const size_t c0 = f->lvl_start[l], c1 = f->lvl_start[l + 1];
#pragma omp parallel for num_threads(nth) schedule(dynamic, 1) if (c1 - c0 > 1)
    for (size_t i = c0; i < c1; ++i) upward_cell(f, f->lvl_cell[i], p, src);
  }
#pragma omp parallel for num_threads(nth) schedule(dynamic, 4)
  for (size_t t = 0; t < ntg; ++t) {
    const rot_ws r = scratch_of(f, hf__thread_id());
    for (size_t e = f->in_start[t]; e < f->in_start[t + 1]; ++e) {
      const size_t k = f->in_list[e] / 2;
      const int back = (int)(f->in_list[e] % 2);
      far_terms o;
      far_pair(f, k, p, src, tgt, &o);
      rot_geometry(&f->tab, o.qq, o.d, r.P, r.er, r.ei, r.g, o.ng);
      if (!back) rot_m2l_many(&f->tab, o.ma, o.lb, nv, o.Ma, o.sma, r.P, r.er, r.ei, r.g, 0, o.Lb, o.slb, r.w);
      else rot_m2l_many(&f->tab, o.mb, o.la, nv, o.Mb, o.smb, r.P, r.er, r.ei, r.g, 1, o.La, o.sla, r.w);
    }
  }
  for (size_t l = 0; l < f->nlvl; ++l) {
    const size_t c0 = f->lvl_start[l], c1 = f->lvl_start[l + 1];
#pragma omp parallel for num_threads(nth) schedule(dynamic, 1) if (c1 - c0 > 1)
    for (size_t i = c0; i < c1; ++i) downward_cell(f, f->lvl_cell[i], p, tgt);
  }
}
#endif

int hf__fmm_eval_order(hf__fmm *f, const double *src, double *tgt, int order) {
  if (!f) return HF_EINVAL;
  if (!f->planned) return fmm_fail(f, HF_EINVAL, "fmm eval: no plan");
  if (f->n && (!src || !tgt)) return fmm_fail(f, HF_EINVAL, "fmm eval: src or tgt is NULL");
  const int ps = f->ps, pt = f->pt, nv = f->nv, qmin = ps > pt ? ps : pt;
  const int p = order < qmin ? qmin : (order > f->p ? f->p : order); /* the cells' order this time */
  /* cell expansions keep the plan's layout (nv x ncoef(plan p)); lower orders are its prefixes */
  const size_t nt = nv * FULL(pt), nc = nv * FULL(f->p);
  if (f->n) memset(tgt, 0, f->n * nt * sizeof *tgt);
  if (f->ncell) memset(f->cm, 0, 2 * f->ncell * nc * sizeof *f->cm);
#ifdef _OPENMP
  const int nth = f->threads < f->rot_threads ? f->threads : f->rot_threads;
  if (nth > 1 && f->rotate) {
    eval_threaded(f, src, tgt, p, nth);
    return HF_OK;
  }
#endif
  /* upward: children have larger ids than their parents */
  for (size_t c = f->ncell; c-- > 0;) upward_cell(f, c, p, src);
  /* far pairs, both directions on one geometry (rotation or irregular table
   * of d = c_b - c_a), at the pair's own order on the cell sides */
  const rot_ws r = scratch_of(f, 0);
  for (size_t k = 0; k < f->nfar; ++k) {
    far_terms o;
    far_pair(f, k, p, src, tgt, &o);
    if (f->rotate) {
      rot_geometry(&f->tab, o.qq, o.d, r.P, r.er, r.ei, r.g, o.ng);
      rot_m2l_many(&f->tab, o.ma, o.lb, nv, o.Ma, o.sma, r.P, r.er, r.ei, r.g, 0, o.Lb, o.slb, r.w);
      rot_m2l_many(&f->tab, o.mb, o.la, nv, o.Mb, o.smb, r.P, r.er, r.ei, r.g, 1, o.La, o.sla, r.w);
    } else {
      irregular(o.ng, o.d, f->ir, f->ii);
      m2l_table(o.ma, o.lb, nv, o.Ma, o.sma, f->ir, f->ii, 0, o.Lb, o.slb);
      m2l_table(o.mb, o.la, nv, o.Mb, o.smb, f->ir, f->ii, 1, o.La, o.sla);
    }
  }
  /* downward */
  for (size_t c = 0; c < f->ncell; ++c) downward_cell(f, c, p, tgt);
  return HF_OK;
}
