/* Generator of lib/multipole/jo_tables.c: coefficient tables of the equal-sphere
 * Jeffrey-Onishi (1984) resistance functions. Build-time tool, not part of the library.
 *
 *   hf_gen_jo_tables OUT.c [K [diag]]   (K = number of series terms, default GEN_K; a third
 *                                        argument prints series-vs-exact diagnostics to stderr)
 *
 * 1. Recurrences of Jeffrey & Onishi (1984). For lambda = 1 the coefficients of the three-index
 *    recurrences depend on (n, s) only, so the sums over p + q = k collapse exactly:
 *    S_{n,k} = sum_{p+q=k} P_{n,p,q} obeys the same recurrence with the last two indices
 *    replaced by their sum, and f_k = 2^k S_{1,k}. Cost O(K^3) instead of O(K^4).
 *    Everything in long double (the f_k / 4^k stay O(1), the S_{n,k} fit easily).
 * 2. rho_m = sigma * f_m / 4^m - (coefficient of q^m of the singular part S_f), i.e. the
 *    coefficients of the regular remainder R_f = F - S_f as a series in q = 2/s.
 * 3. Near contact (xi = s - 2 <= HF__JO_XI_SW): node values of R_f at Chebyshev points,
 *    x- and c-functions from the exact bispherical solutions (Stimson & Jeffery 1926;
 *    Maude 1961 / Brenner 1961; Jeffery 1915), y-functions from the K-term series of rho_m.
 *    Chebyshev coefficients by the discrete cosine transform. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include "internal/jeffrey_onishi.h"

#ifndef GEN_K
#define GEN_K 1000
#endif

typedef long double R;
#define HF_PI_L 3.141592653589793238462643383279502884L

static int K;

enum { FAM_XA, FAM_Y, FAM_YC, FAM_XC };

/* Arrays are stored by anti-diagonals: element (n, k) at row n + k + 2, column n, so that
 * the inner sums over s (fixed n + k' = const) run over contiguous memory. Elements with
 * negative k' are never written and stay 0, as the recurrences require. */
static size_t W;
#define AT(A, n, k) (A)[(size_t)((n) + (k) + 2) * W + (size_t)(n)]
#define ROW(A, c) ((A) + (size_t)((c) + 2) * W)

/* Fill a1[k] = S^P_{1,k} / 2^k and a2[k] = S^Q_{1,k} / 2^k (so f_k / 4^k = a1, and
 * f^YB_k / 4^k = 2 a2, f^YC_k / 4^k = a2). */
static int recur(int fam, R *a1, R *a2)
{
  W = (size_t)K + 3;
  size_t sz = (size_t)(2 * K + 6) * W;
  R *P = calloc(sz, sizeof(R)), *Q = calloc(sz, sizeof(R)), *V = calloc(sz, sizeof(R));
  R *inv = malloc(sizeof(R) * (size_t)(4 * K + 12));
  if (!P || !Q || !V || !inv) { free(P); free(Q); free(V); free(inv); return -1; }
  inv[0] = 0;
  for (int i = 1; i < 4 * K + 12; i++) inv[i] = 1.0L / (R)i;
  if (fam == FAM_XA || fam == FAM_Y || fam == FAM_XC) AT(P, 1, 0) = 1.0L;
  if (fam == FAM_XA || fam == FAM_Y) AT(V, 1, 0) = 1.0L;
  if (fam == FAM_YC) AT(Q, 1, 0) = 1.0L;
  /* (n, k) refers only to (n', k') with n' + k' <= k - n + 1, so f_K = 2^K S_{1,K} needs only
   * n + k <= K + 1 */
  for (int k = 1; k <= K; k++) {
    const int nmax = (k + 1 < K + 1 - k) ? k + 1 : K + 1 - k;
    for (int n = 1; n <= nmax; n++) {
      const R nn = n, in1 = inv[n + 1];
      const R An = nn * (2 * nn + 1) / 2 * in1, Bn = nn * (2 * nn - 1) / 2 * in1;
      const R Cn = nn * (4 * nn * nn - 1) / 2 * in1, Dn = (2 * nn + 1) / 2 * in1;
      const R En = 2 * (4 * nn * nn - 1) / 3 * in1, Gn = 3 / (2 * nn) * in1;
      /* rows of the operands: index sums k - n + 1, k - n - 1, k - n */
      const R *P1 = ROW(P, k - n + 1), *P3 = ROW(P, k - n - 1), *V3 = ROW(V, k - n - 1);
      const R *Q2 = ROW(Q, k - n), *P2 = ROW(P, k - n), *Q3 = ROW(Q, k - n - 1);
      R p = 0, q = 0, v = 0;
      R c0 = 1.0L; /* C(n+s, n) built incrementally; C(n+s, n+1) = C(n+s, n) s/(n+1) */
      const int smax = k - n + 1;
      if (fam == FAM_XA) {
        for (int s = 1; s <= smax; s++) {
          const R ss = s;
          c0 *= (nn + ss) * inv[s];
          p += c0 * (An * (2 * nn * ss - nn - ss + 2) * inv[2 * s - 1] * inv[n + s] * P1[s]
                     - Bn * P3[s] - Cn * inv[2 * s + 1] * V3[s]);
          v += c0 * P3[s];
        }
      } else if (fam == FAM_Y || fam == FAM_YC) {
        for (int s = 1; s <= smax; s++) {
          const R ss = s;
          c0 *= (nn + ss) * inv[s];
          const R c1 = c0 * ss * in1;
          p += c1 * (Dn * (3 * (nn + ss) - (nn * ss + 1) * (2 * nn * ss - ss - nn + 2)) * inv[s] * inv[n + s] *
                         inv[2 * s - 1] * P1[s]
                     + Bn * P3[s] + Cn * inv[2 * s + 1] * V3[s] - En * Q2[s]);
          q += c1 * (ss * in1 * Q3[s] - Gn * inv[s] * P2[s]);
          v += c1 * P3[s];
        }
      } else {
        for (int s = 1; s <= smax; s++) {
          c0 *= (nn + s) * inv[s];
          p += c0 * (R)s * in1 * P3[s];
        }
      }
      AT(P, n, k) = p;
      AT(Q, n, k) = q;
      AT(V, n, k) = (fam == FAM_XA) ? p - 2 * nn * in1 * inv[2 * n + 3] * v
                                    : p + 2 * nn * in1 * inv[2 * n + 3] * v;
    }
  }
  for (int k = 0; k <= K; k++) {
    a1[k] = ldexpl(AT(P, 1, k), -k);
    a2[k] = ldexpl(AT(Q, 1, k), -k);
  }
  free(P); free(Q); free(V); free(inv);
  return 0;
}

/* ---- exact bispherical solutions, s = 2 cosh(alpha) ---- */

/* 2 sinh(x) - N sinh(2 alpha), x = N alpha, without cancellation for small x. */
static R dbren(R N, R al)
{
  R x = N * al;
  if (x > 1.0L) return 2 * sinhl(x) - N * sinhl(2 * al);
  R sum = 0, a2 = al * al, apow = al, fact = 1, Np = N, p2 = 1;
  for (int k = 1; k < 40; k++) {
    apow *= a2; Np *= N * N; p2 *= 4; fact *= (R)(2 * k) * (R)(2 * k + 1);
    R term = 2 * apow * (Np - N * p2) / fact;
    sum += term;
    if (fabsl(term) < 1e-24L * fabsl(sum)) break;
  }
  return sum;
}

/* X11A + X12A (equal velocities, Stimson & Jeffery), X11A - X12A (approach, Maude/Brenner),
 * X11C - X12C (counter-rotation) and X11C + X12C (co-rotation) (Jeffery 1915). */
static void bispherical(R xi, R out[4])
{
  R sha = sqrtl(xi * (4 + xi)) / 2, al = asinhl(sha);
  R s2a = sinhl(2 * al), sha2 = sha * sha;
  R lsj = 0, lb = 0;
  for (int n = 1; n < 10000000; n++) {
    R N = 2 * n + 1, x = N * al, w = (R)n * (n + 1) / ((R)(2 * n - 1) * (2 * n + 3));
    R D = 2 * sinhl(x) + N * s2a;
    R tsj = w * (-2 * expm1l(-x) + N * s2a + N * N * sha2) / D;
    R tb = w * (2 + 2 * expl(-x) + N * N * sha2 + N * s2a) / dbren(N, al);
    lsj += tsj; lb += tb;
    if (x > 60 && fabsl(tb) < 1e-23L * lb) break;
  }
  lsj *= 4 * sha / 3; lb *= 4 * sha / 3;
  R cm = 0, cp = 0;
  for (int n = 1; n < 10000000; n++) {
    R r = sha / sinhl(n * al), t3 = r * r * r;
    cm += t3; cp += (n % 2) ? t3 : -t3;
    if (t3 < 1e-24L) break;
  }
  out[0] = lsj; out[1] = lb; out[2] = cm; out[3] = cp;
}

static void write_table(FILE *fp, const char *name, int n1, int n2, double *v)
{
  fprintf(fp, "const double %s[HF__JO_NFUNC][%s] = {\n", name, n2 == HF__JO_NRHO ? "HF__JO_NRHO" : "HF__JO_NCHEB");
  for (int f = 0; f < n1; f++) {
    fprintf(fp, "  {");
    for (int i = 0; i < n2; i++)
      fprintf(fp, "%s%.17e,", (i % 3 == 0) ? "\n    " : " ", v[f * n2 + i]);
    fprintf(fp, "\n  },\n");
  }
  fprintf(fp, "};\n\n");
}

int main(int argc, char **argv)
{
  if (argc < 2) {
    fprintf(stderr, "usage: %s OUT.c [K]\n", argv[0]);
    return 2;
  }
  K = (argc > 2) ? atoi(argv[2]) : GEN_K;
  if (K < HF__JO_MMAX + 1) {
    fprintf(stderr, "K must be > %d\n", HF__JO_MMAX);
    return 2;
  }
  R *seq[6];
  for (int i = 0; i < 6; i++) seq[i] = calloc((size_t)K + 1, sizeof(R));
  R *tmp = calloc((size_t)K + 1, sizeof(R));
  for (int i = 0; i < 6; i++) if (!seq[i]) return 1;
  if (!tmp) return 1;
  /* seq: 0 XA, 1 YA, 2 YB, 3 XC, 4 YC (as f_k / 4^k) */
  if (recur(FAM_XA, seq[0], tmp) || recur(FAM_Y, seq[1], seq[2]) || recur(FAM_XC, seq[3], tmp) ||
      recur(FAM_YC, tmp, seq[4]))
    return 1;
  for (int k = 0; k <= K; k++) seq[2][k] *= 2;
  static const int src[HF__JO_NFUNC] = {0, 0, 1, 1, 2, 2, 3, 3, 4, 4};
  /* signs of the far-field series (Jeffrey & Onishi 1984): X11A = sum_even T, X12A = -sum_odd T, ... Y12C = +sum_odd T */
  static const int sgn[HF__JO_NFUNC] = {1, -1, 1, -1, 1, -1, 1, -1, 1, 1};

  /* remainder coefficients rho_m, m = 0..K */
  R *rho = calloc((size_t)HF__JO_NFUNC * (size_t)(K + 1), sizeof(R));
  if (!rho) return 1;
  for (int f = 0; f < HF__JO_NFUNC; f++)
    for (int m = hf__jo_parity(f); m <= K; m += 2)
      rho[(size_t)f * (K + 1) + m] = sgn[f] * seq[src[f]][m] - (R)hf__jo_singular_coef(f, m);

  static double trho[HF__JO_NFUNC * HF__JO_NRHO], tcheb[HF__JO_NFUNC * HF__JO_NCHEB];
  for (int f = 0; f < HF__JO_NFUNC; f++)
    for (int i = 0; i < HF__JO_NRHO; i++)
      trho[f * HF__JO_NRHO + i] = (double)rho[(size_t)f * (K + 1) + hf__jo_parity(f) + 2 * i];

  /* Chebyshev interpolation of R_f on [0, XI_SW] in xi.
   * Mean of m^3 rho_m over (K/2, K]: the smooth part of the coefficients' decay */
  R cmean[HF__JO_NFUNC];
  for (int f = 0; f < HF__JO_NFUNC; f++) {
    R sum = 0;
    int cnt = 0;
    for (int m = K / 2 + 1; m <= K; m++)
      if (m % 2 == hf__jo_parity(f)) { sum += rho[(size_t)f * (K + 1) + m] * (R)m * m * m; cnt++; }
    cmean[f] = sum / cnt;
  }
  const int N = HF__JO_NCHEB;
  static R node[HF__JO_NFUNC][HF__JO_NCHEB];
  for (int j = 0; j < N; j++) {
    double xi0 = HF__JO_XI_SW * 0.5 * (1.0 + cos(HF_PI_L * (j + 0.5) / N));
    double s = 2.0 + xi0, xi = s - 2.0; /* the node as the evaluator will see it */
    R q = 2.0L / (R)s, qm[2] = {1.0L, q};
    R ser[HF__JO_NFUNC] = {0};
    for (int m = 0; m <= K; m++) {
      int p = m % 2;
      for (int f = 0; f < HF__JO_NFUNC; f++)
        if (hf__jo_parity(f) == p) ser[f] += rho[(size_t)f * (K + 1) + m] * qm[p];
      qm[p] *= q * q;
    }
    /* Tail beyond K: m^3 rho_m tends to a constant plus an oscillation of zero mean
     * (the log singular parts are removed); the tail is modelled as cmean * T_K(q),
     * T_K(q) = sum_{m > K} q^m / m^3 (m of the parity of f). */
    R tl[2] = {0, 0}; /* T_K(q) for even and odd m */
    {
      R qq = 1.0L;
      const long mmax = 200000L;
      for (long m = 1; m <= mmax; m++) {
        qq *= q;
        if (m > K) {
          tl[m % 2] += qq / ((R)m * (R)m * (R)m);
          if (qq < 1e-30L) break;
        }
      }
      /* beyond mmax: sum over one parity of q^m / m^3 <= q^mmax / (4 mmax^2) (~1e-12 of T_K) */
      R rest = qq / (4.0L * (R)mmax * (R)mmax);
      tl[0] += rest;
      tl[1] += rest;
    }
    for (int f = 0; f < HF__JO_NFUNC; f++) ser[f] += cmean[f] * tl[hf__jo_parity(f)];
    double S[HF__JO_NFUNC];
    hf__jo_singular(s, S);
    R bx[4];
    bispherical((R)xi, bx);
    R ex[HF__JO_NFUNC];
    ex[HF__JO_X11A] = (bx[0] + bx[1]) / 2;
    ex[HF__JO_X12A] = (bx[0] - bx[1]) / 2;
    ex[HF__JO_X11C] = (bx[3] + bx[2]) / 2;
    ex[HF__JO_X12C] = (bx[3] - bx[2]) / 2;
    for (int f = 0; f < HF__JO_NFUNC; f++) {
      int xc = (f == HF__JO_X11A || f == HF__JO_X12A || f == HF__JO_X11C || f == HF__JO_X12C);
      node[f][j] = xc ? ex[f] - (R)S[f] : ser[f];
      if (argc > 3) /* diagnostics: series vs exact */
        fprintf(stderr, "xi=%.3e f=%d series-exact=% .3Le node=%.19Le\n", xi, f,
                xc ? ser[f] - (ex[f] - (R)S[f]) : 0.0L, node[f][j]);
    }
  }
  for (int f = 0; f < HF__JO_NFUNC; f++)
    for (int k = 0; k < N; k++) {
      R c = 0;
      for (int j = 0; j < N; j++) c += node[f][j] * cosl(HF_PI_L * k * (j + 0.5L) / N);
      c *= 2.0L / N;
      if (k == 0) c /= 2;
      tcheb[f * N + k] = (double)c;
    }

  FILE *fp = fopen(argv[1], "w");
  if (!fp) return 1;
  fprintf(fp, "/* GENERATED by lib/multipole/gen_jo_tables.c (K = %d series terms). Do not edit:\n"
              " * regenerate with  hf_gen_jo_tables lib/multipole/jo_tables.c  (the ctest\n"
              " * jeffrey_onishi_tables checks that this file is up to date). */\n"
              "#include \"internal/jeffrey_onishi.h\"\n\n", K);
  fprintf(fp, "/* rho_m, m = p + 2i: coefficients of (2/s)^m of the regular remainder R_f */\n");
  write_table(fp, "hf__jo_rho", HF__JO_NFUNC, HF__JO_NRHO, trho);
  fprintf(fp, "/* Chebyshev coefficients of R_f in x = 2 xi / HF__JO_XI_SW - 1 */\n");
  write_table(fp, "hf__jo_cheb", HF__JO_NFUNC, HF__JO_NCHEB, tcheb);
  if (fclose(fp) != 0) return 1;
  for (int i = 0; i < 6; i++) free(seq[i]);
  free(tmp); free(rho);
  return 0;
}
